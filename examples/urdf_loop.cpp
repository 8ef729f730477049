// examples/urdf_loop.cpp: the task-space controller on an arm read from a URDF at run
// time, in a 1 kHz loop the way a robot would run it.
//
//   urdf_loop <file.urdf> <base_link> <tip_link> [--pose] [--seconds S]
//             [--nominal-scale s] [--payload KG] [--q-start q1,...,qN] [--lock JOINT=VALUE]...
//
// Configuration (allocates, may throw; before the loop):
//  - the chain base_link -> tip_link from the URDF (rac/chain/urdf_loader.hpp, rac::urdf);
//    the joint count is the URDF's, chosen at run time (rac::kDynamicJoints, 1 to
//    rac::kMaxJoints = 12 joints, no heap in the loop);
//  - the nominal model: the URDF with every mass and inertia x s (default 0.8: the stated
//    error); the controller never sees the true arm;
//  - a start configuration and a reachable path, by the rule of Python's
//    rac.Scenario.for_arm: a start away from the joint limits and singularities, a
//    horizontal circle (0.1 m, or 15 % of the reach if smaller, 1 rad/s) through its tip
//    and, for --pose, +-10 degrees about the base x axis; the start and the whole path
//    solved by rac::initial_configuration (rac/task/initial_configuration.hpp, the function
//    Python's for_arm calls), the run starting at rest 10 mm off the path;
//  - gains and priors from the nominal model at q0 (rac::default_gains,
//    rac/task/default_gains.hpp: the rules Python's for_arm uses) written into the
//    controller's configuration by rac::apply_default_gains;
//  - the plant standing in for the robot: rac::ChainPlant on the true arm as the closed
//    loop of a scenario configures it (rac::scenario_plant), with a payload (--payload KG,
//    default 10 % of the arm's mass, centre of mass 5 cm out of the tip; 0: none)
//    attached at 4 s without telling the controller.
// The loop (allocation-free, counted): one TaskController::step per period released by
// absolute deadlines (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)), the plant stepped
// by one period. At the end: the error figures of rac::task_metrics (the definitions of
// Python's SimulationResult.metrics()), the step's compute time, overruns, status bits.
//
// Exit status: 0 when the run ends without a fault, 1 on a fault status, 2 on bad
// arguments, 3 when the URDF or the configuration is refused (the reason on stderr).
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <map>
#include <string>
#include <vector>

#include "rac/chain/urdf_loader.hpp"
#include "rac/task/chain_simulation.hpp"
#include "rac/task/damped_inverse.hpp"
#include "rac/task/default_gains.hpp"
#include "rac/task/pose.hpp"
#include "rac/task/position3.hpp"
#include "rac/task/setup.hpp"

// ---- the allocation count of the loop (this example's own check, not needed in a loop) ----
// On glibc the program's malloc, calloc, realloc and free take the place of the C
// library's (Eigen and operator new end in them) and count the calls while the window is
// open; elsewhere nothing is counted (-1).
namespace alloc_count {
std::atomic<bool> on{false};
std::atomic<long> calls{0};
inline void hit() noexcept {
  if (on.load(std::memory_order_relaxed)) calls.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace alloc_count
#if defined(__GLIBC__)
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void __libc_free(void*);
void* malloc(std::size_t n) {
  alloc_count::hit();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t s) {
  alloc_count::hit();
  return __libc_calloc(n, s);
}
void* realloc(void* p, std::size_t n) {
  alloc_count::hit();
  return __libc_realloc(p, n);
}
void free(void* p) {
  if (p) alloc_count::hit();
  __libc_free(p);
}
}
#endif
/// Opens (true) or closes (false) the window; on closing, the calls counted in it.
long alloc_window(bool open) {
  if (open) {
    alloc_count::calls.store(0);
    alloc_count::on.store(true);
    return 0;
  }
  alloc_count::on.store(false);
#if defined(__GLIBC__)
  return alloc_count::calls.load();
#else
  return -1;
#endif
}

namespace {

constexpr int N = rac::kDynamicJoints;
using Vec = rac::JointVec<N>;
constexpr long long kNsPerSec = 1000000000LL;

struct Options {
  std::string urdf, base, tip;
  bool pose = false;
  double seconds = 10.0;
  double nominal_scale = 0.8;
  double payload = -1.0;  // kg; < 0: 10 % of the arm's mass
  std::vector<double> q_start;
  std::map<std::string, double> locked;  // joints held at a value (a gripper's fingers)
};

int usage(const char* argv0, const std::string& why) {
  if (!why.empty()) std::fprintf(stderr, "%s: %s\n", argv0, why.c_str());
  std::fprintf(stderr,
               "usage: %s <file.urdf> <base_link> <tip_link> [--pose] [--seconds S] [--nominal-scale s] "
               "[--payload KG] [--q-start q1,...,qN] [--lock JOINT=VALUE]...\n"
               "  --pose            6-D pose task (default: 3-D tip position)\n"
               "  --seconds S       run S seconds at 1 kHz (default 10)\n"
               "  --nominal-scale s the controller's model = URDF masses and inertias x s (default 0.8)\n"
               "  --payload KG      payload attached unannounced at 4 s (default: 10 %% of the arm's mass; 0: none)\n"
               "  --q-start q,...   start configuration of the search [rad or m] (default: chosen)\n"
               "  --lock J=V        hold joint J at V [rad or m] (a joint off the chain, e.g. a gripper's finger)\n",
               argv0);
  return 2;
}

bool number(const char* s, double& x) {
  char* end = nullptr;
  x = std::strtod(s, &end);
  return end != s && *end == '\0' && std::isfinite(x);
}

long long now_ns() {
  timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<long long>(t.tv_sec) * kNsPerSec + t.tv_nsec;
}

double quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0.0;
  const std::size_t i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(sorted.size()))) - 1;
  return sorted[std::min(i, sorted.size() - 1)];
}

// ---- the start and the path: the rule of rac.Scenario.for_arm (rac/arm_scenario.py) ----

/// Manipulability of the task Jacobian (M rows), weighted by the distance to the joint
/// limits and by the tip's distance from the base axis (a tip over the base is singular
/// for most arms). The manipulability is the controller's own (rac::DampedInverse).
template <int M>
double start_score(const rac::SerialChain<N>& arm, const Vec& q, double reach) {
  rac::ChainData<N> d(arm);
  rac::ChainJacobian<N> J;
  rac::tip_jacobian(arm, d, q, J);
  rac::DampedInverse<M, N> inv;
  inv.compute(rac::JointColsMat<M, N>(J.template topRows<M>()), 1.0, 0.02);
  const double w = inv.w;
  double margin = INFINITY;
  for (int i = 0; i < arm.dof(); ++i) {
    const double lo = arm.lower()[i], hi = arm.upper()[i];
    const double span = std::isfinite(hi - lo) ? hi - lo : 2.0 * M_PI;
    margin = std::min(margin, std::min(q[i] - lo, hi - q[i]) / span);
  }
  const double radial = std::hypot(d.oMtip.p[0], d.oMtip.p[1]);
  return w * std::min(1.0, 4.0 * margin) * std::min(1.0, radial / std::max(0.3 * reach, 1e-9));
}

/// The start q0 and the path (throws std::invalid_argument when no candidate reaches it).
template <int M>
void reachable_start(const rac::SerialChain<N>& arm, const std::vector<double>& q_start, rac::TaskPath& path,
                     Vec& q0) {
  const bool pose = M == 6;
  const int n = arm.dof();
  double reach = arm.tip().p.norm();  // sum of the joint offsets and the tip offset
  for (int i = 1; i < n; ++i) reach += arm.placement(i).p.norm();
  const double r = std::min(0.1, 0.15 * reach);
  const Eigen::Vector3d e0 = 0.01 * Eigen::Vector3d(1.0, 1.0, -1.0) / std::sqrt(3.0);
  std::vector<Vec> cands;
  if (!q_start.empty()) {
    cands.push_back(Eigen::Map<const Eigen::VectorXd>(q_start.data(), n));
  } else {  // the middle of the limits and 24 points within 30 % of the half range about it
    Vec mid(n), half(n);
    for (int i = 0; i < n; ++i) {
      const double lo = std::isfinite(arm.lower()[i]) ? arm.lower()[i] : -M_PI;
      const double hi = std::isfinite(arm.upper()[i]) ? arm.upper()[i] : M_PI;
      mid[i] = 0.5 * (lo + hi);
      half[i] = 0.5 * (hi - lo);
    }
    for (int k = 1; k <= 24; ++k) {  // a fixed low-discrepancy set (Weyl sequence), u in [-1, 1)
      Vec q = mid;
      for (int i = 0; i < n; ++i) {
        const double a = std::sqrt(static_cast<double>(2 + 3 * i)) * k;
        q[i] += 0.3 * half[i] * (2.0 * (a - std::floor(a)) - 1.0);
      }
      cands.push_back(q);
    }
    cands.push_back(mid);
  }
  std::vector<std::pair<double, std::size_t>> order;
  for (std::size_t k = 0; k < cands.size(); ++k) order.emplace_back(-start_score<M>(arm, cands[k], reach), k);
  std::stable_sort(order.begin(), order.end());
  std::string last;
  for (std::size_t c = 0; c < std::min<std::size_t>(8, order.size()); ++c) {
    const Vec& qs = cands[order[c].second];
    rac::ChainData<N> d(arm);
    rac::forward_kinematics(arm, d, qs);
    rac::TaskPath p;
    p.centre = d.oMtip.p - Eigen::Vector3d(r, 0.0, 0.0);  // through the start tip at t = 0
    p.radius = r;
    p.normal = Eigen::Vector3d::UnitZ();
    p.R0 = d.oMtip.R;
    p.amplitude = pose ? 10.0 * M_PI / 180.0 : 0.0;
    try {
      const Vec q = rac::initial_configuration(arm, p, e0, qs, pose, "urdf_loop");
      if (start_score<M>(arm, q, reach) < 0.2 * start_score<M>(arm, qs, reach)) {
        last = "urdf_loop.path: the start configuration is close to a singularity";
        continue;
      }
      path = p;
      q0 = q;
      return;
    } catch (const std::invalid_argument& e) {
      last = e.what();
    }
  }
  throw std::invalid_argument("no reachable default path found (" + last + "); pass --q-start");
}

template <template <class> class TaskT>
int run(const Options& o, const rac::ChainDescription& urdf) {
  using Scenario = rac::ChainTaskScenario<N, TaskT>;
  using Controller = typename Scenario::Controller;

  // ---- configuration (allocates, throws) ----
  Scenario sc;
  sc.name = urdf.name + (o.pose ? "_pose" : "_position");
  sc.arm = urdf;
  sc.nominal_scale = o.nominal_scale;
  sc.unknown = rac::Unknown::payload_and_link_scales;
  const rac::SerialChain<N> truth(sc.arm);
  const rac::SerialChain<N> nominal = sc.nominal_model();  // the URDF x nominal_scale
  const int n = truth.dof();
  reachable_start<TaskT<rac::ChainModel<N>>::M>(truth, o.q_start, sc.path, sc.q0);
  sc.qd0 = Vec::Zero(n);
  sc.friction.viscous = Vec::Zero(n);
  sc.friction.coulomb = Vec::Zero(n);
  sc.duration = o.seconds;
  sc.substeps = 1;

  double arm_mass = 0.0, nominal_mass = 0.0;
  for (int i = 0; i < n; ++i) {
    arm_mass += truth.parameters()[10 * i];
    nominal_mass += nominal.parameters()[10 * i];
  }
  const double payload_mass = o.payload < 0.0 ? 0.1 * arm_mass : o.payload;
  if (payload_mass > 0.0) {
    sc.payload_enabled = true;
    sc.payload_time = 4.0;
    sc.payload = rac::box_payload(payload_mass, Eigen::Vector3d(0.0, 0.0, 0.05), Eigen::Vector3d::Constant(0.08));
  }

  rac::DefaultGainsOptions go;
  go.dt = 1e-3;
  go.rated_payload = 0.25 * nominal_mass;            // Python's default: a quarter of the nominal arm's mass
  go.stated_error = std::abs(1.0 / o.nominal_scale - 1.0);
  go.task_dim = TaskT<rac::ChainModel<N>>::M;
  const rac::DefaultGains g = rac::default_gains(nominal, sc.q0, go);
  const rac::ChainModel<N> model(nominal, sc.unknown);
  sc.controller = typename Scenario::Config(model.num_parameters(), n);
  rac::apply_default_gains(g, sc.controller);
  sc.controller.dt = go.dt;
  sc.validate();

  Controller ctrl(model, sc.controller);
  rac::ChainPlant<N> plant = rac::scenario_plant(sc, truth);
  plant.reset(sc.q0, sc.qd0);

  const long periods = std::lround(sc.duration / sc.controller.dt);
  rac::ChainTaskLog log;  // what task_metrics reads, sized once
  log.dof = n;
  log.dt = sc.controller.dt;
  log.t.resize(periods);
  log.tau.resize(static_cast<std::size_t>(n) * periods);
  log.e_p.resize(3 * periods);
  log.e_o.resize(3 * periods);
  std::vector<double> step_us(periods);
  rac::ChainData<N> fk(truth);  // the true tip, for the report (outside the timed step)
  typename Controller::Measurement m;
  m.q = sc.q0;
  m.qd = sc.qd0;

  const bool mem_locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
  sched_param sp{};
  sp.sched_priority = 80;
  const bool fifo = sched_setscheduler(0, SCHED_FIFO, &sp) == 0;

  // ---- the 1 kHz loop: no allocation, no exception ----
  const long long period_ns = std::llround(sc.controller.dt * 1e9);
  long overruns = 0;
  std::uint32_t status_union = 0, plant_status = 0;
  long long deadline = now_ns() + period_ns;
  alloc_window(true);
  for (long k = 0; k < periods; ++k) {
    const timespec ts{static_cast<time_t>(deadline / kNsPerSec), static_cast<long>(deadline % kNsPerSec)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
    }  // EINTR: sleep again to the same deadline
    const double t = static_cast<double>(k) * sc.controller.dt;
    m.q = plant.q();  // measure (perfect joint sensors)
    m.qd = plant.qd();
    const rac::TaskReference r = sc.path(t);
    const long long t0 = now_ns();
    const auto& out = ctrl.step(m, r);  // control
    const long long t1 = now_ns();
    status_union |= out.status;
    plant_status |= plant.step(out.tau);  // actuate: the simulated arm over the coming period

    rac::forward_kinematics(truth, fk, m.q);  // the true tip's error, for the report
    const Eigen::Vector3d ep = r.p - fk.oMtip.p;
    const Eigen::Vector3d eo = o.pose ? rac::so3::log(r.R * fk.oMtip.R.transpose()) : Eigen::Vector3d::Zero();
    log.t[k] = t;
    for (int i = 0; i < n; ++i) log.tau[n * k + i] = out.tau[i];
    for (int i = 0; i < 3; ++i) {
      log.e_p[3 * k + i] = ep[i];
      log.e_o[3 * k + i] = eo[i];
    }
    step_us[k] = 1e-3 * static_cast<double>(t1 - t0);
    deadline += period_ns;
    const long long end = now_ns();
    if (end > deadline) {
      ++overruns;
      while (deadline < end) deadline += period_ns;  // skip missed releases instead of bursting
    }
  }
  const long allocations = alloc_window(false);
  log.n = static_cast<std::size_t>(periods);

  // ---- report ----
  const rac::TaskMetrics mt =
      rac::task_metrics(log, g.tau_max, 1.0, sc.payload_enabled && sc.payload_time < sc.duration ? sc.payload_time : -1.0);
  std::sort(step_us.begin(), step_us.end());
  std::printf("urdf_loop: %s, %d joints (%s .. %s), %s task, %ld periods of %.3f ms\n", urdf.name.c_str(), n,
              urdf.base_link.c_str(), urdf.tip_link.c_str(), TaskT<rac::ChainModel<N>>::name, periods,
              sc.controller.dt * 1e3);
  std::printf("  nominal model: URDF masses and inertias x %.3g; payload %.3f kg at %.1f s (not told to the controller)\n",
              sc.nominal_scale, sc.payload_enabled ? payload_mass : 0.0, sc.payload_time);
  std::printf("  gains from the nominal model: alpha %.1f 1/s, rho %.2f N m, boundary layer %.4f rad/s, "
              "%d parameters adapted\n", g.alpha, g.rho, g.boundary_layer, ctrl.num_parameters());
  std::printf("  path: circle r = %.3f m about (%.3f, %.3f, %.3f) m, start %.0f mm off it\n", sc.path.radius,
              sc.path.centre[0], sc.path.centre[1], sc.path.centre[2], 10.0);
  std::printf("  scheduling: SCHED_FIFO %s, mlockall %s\n", fifo ? "on" : "unavailable (not root?)",
              mem_locked ? "on" : "unavailable");
  std::printf("  step compute time [us]: median %.2f  p99 %.2f  max %.2f\n", quantile(step_us, 0.5),
              quantile(step_us, 0.99), step_us.empty() ? 0.0 : step_us.back());
  std::printf("  overruns: %ld; heap allocations in the loop: %ld\n", overruns, allocations);
  std::printf("  max |e_p| from 1 s on, outside 0.5 s after the payload: %.3f mm", mt.max_e_mm);
  if (o.pose) std::printf("; max |e_o|: %.4f deg", mt.max_e_deg);
  std::printf("\n  chattering: %.4f N m/sample; torque / effort: %.2f\n", mt.chattering, mt.torque_ratio);
  std::printf("  status: controller bits seen 0x%02x (%s), plant bits 0x%02x\n", static_cast<unsigned>(status_union),
              rac::status::is_fault(status_union) ? "FAULT" : "no fault", static_cast<unsigned>(plant_status));
  return rac::status::is_fault(status_union) || rac::status::is_fault(plant_status) ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  std::vector<std::string> pos;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](double& x) { return i + 1 < argc && number(argv[++i], x); };
    if (a == "--help" || a == "-h") {
      usage(argv[0], "");
      return 0;
    } else if (a == "--pose") {
      o.pose = true;
    } else if (a == "--seconds") {
      if (!value(o.seconds) || !(o.seconds >= 0.002 && o.seconds <= 3600.0))
        return usage(argv[0], "--seconds needs a number of seconds in [0.002, 3600]");
    } else if (a == "--nominal-scale") {
      if (!value(o.nominal_scale) || !(o.nominal_scale > 0.0)) return usage(argv[0], "--nominal-scale needs a number > 0");
    } else if (a == "--payload") {
      if (!value(o.payload) || !(o.payload >= 0.0)) return usage(argv[0], "--payload needs a mass >= 0 kg");
    } else if (a == "--q-start") {
      if (i + 1 >= argc) return usage(argv[0], "--q-start needs q1,...,qN");
      const std::string list = argv[++i];
      for (std::size_t b = 0; b <= list.size();) {
        const std::size_t e = std::min(list.find(',', b), list.size());
        double x;
        if (!number(list.substr(b, e - b).c_str(), x)) return usage(argv[0], "--q-start: '" + list + "' is not a list of numbers");
        o.q_start.push_back(x);
        b = e + 1;
      }
    } else if (a == "--lock") {
      const std::string jv = i + 1 < argc ? argv[++i] : "";
      const std::size_t eq = jv.find('=');
      double x;
      if (eq == std::string::npos || eq == 0 || !number(jv.c_str() + eq + 1, x))
        return usage(argv[0], "--lock needs JOINT=VALUE (got '" + jv + "')");
      o.locked[jv.substr(0, eq)] = x;
    } else if (a.size() > 1 && a[0] == '-' && !std::isdigit(static_cast<unsigned char>(a[1]))) {
      return usage(argv[0], "unknown option '" + a + "'");
    } else {
      pos.push_back(a);
    }
  }
  if (pos.size() != 3) return usage(argv[0], "needs <file.urdf> <base_link> <tip_link>");
  o.urdf = pos[0];
  o.base = pos[1];
  o.tip = pos[2];

  try {
    const rac::ChainDescription d = rac::chain_from_urdf_file(o.urdf, o.base, o.tip, o.locked);
    const int n = static_cast<int>(d.joints.size());
    if (n > rac::kMaxJoints)
      throw std::invalid_argument("the chain has " + std::to_string(n) + " moving joints; at most rac::kMaxJoints = " +
                                  std::to_string(rac::kMaxJoints));
    if (o.pose && n < 6)
      throw std::invalid_argument("the pose task needs at least 6 moving joints; the chain has " + std::to_string(n) +
                                  ": drop --pose");
    if (!o.q_start.empty() && static_cast<int>(o.q_start.size()) != n)
      throw std::invalid_argument("--q-start has " + std::to_string(o.q_start.size()) + " values; the chain has " +
                                  std::to_string(n) + " moving joints");
    return o.pose ? run<rac::Pose6>(o, d) : run<rac::Position3>(o, d);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "urdf_loop: %s: %s\n", o.urdf.c_str(), e.what());
    return 3;
  }
}

// tests/cpp/fuzz_controller.cpp: a seeded random driver over controller configurations
// and inputs (issue 13). For every configuration the constructor accepts, every step
// of a random input sequence must return a finite torque, within tau_max when the
// limit is on, with no allocation (counted by alloc_count.hpp, except under ASan,
// whose allocator the counter cannot interpose). Configurations the constructor
// refuses must be refused with std::invalid_argument (anything else fails).
//
//   fuzz_controller [--configs N] [--steps S] [--seed K]
//
// CTest runs a short pass (a few seconds); docs/faults.md has the long run's command
// and figures. The inputs mix the nominal circle, near-singular elbows, huge and tiny
// magnitudes, values just inside and outside input_limit, NaN and +-Inf, and jumps.
//
// The same holds for the N-joint controller on the shipped arms (rac/task/):
// TaskController<ChainModel<7>, Position3> on the Panda and
// TaskController<ChainModel<6>, Pose6> on the UR5, with random configurations (nominal
// model = the URDF scaled, payload or all-link unknowns, diagonal or full K and Gamma)
// and inputs: random configurations within the joint limits, references near the
// reachable tip poses, singular poses (stretched elbow, aligned wrist axes, both within
// 1e-9 rad), references out of reach, NaN, +-Inf and huge values in any measured or
// reference field, orientation references that are not rotations. By default
// max(1, configs / 10) configurations per arm (--chain-configs N overrides).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <optional>
#include <stdexcept>

#include "check.hpp"
#include "fuzz_rng.hpp"
#include "rac/controller.hpp"
#include "rac/dynamics.hpp"
#include "rac/kinematics.hpp"
#include "rac/path.hpp"
#include "rac/task/chain_model.hpp"
#include "rac/task/controller.hpp"
#include "rac/task/pose.hpp"
#include "rac/task/position3.hpp"
#include "rac/task/robots/panda.hpp"
#include "rac/task/robots/ur5.hpp"
#include "rac/task/two_link_controller.hpp"

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define RAC_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define RAC_ASAN 1
#endif
#if !defined(RAC_ASAN) && defined(__GLIBC__)
#include "alloc_count.hpp"
#define RAC_FUZZ_COUNT 1
#endif

using namespace rac;

namespace {

using rac_test::Rng;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

ControllerConfig random_config(Rng& r) {
  ControllerConfig c;
  c.law = static_cast<Law>(r.pick(5));
  const bool wild = r.coin(0.15);  // extreme but (mostly) valid magnitudes
  const double lo = wild ? 1e-6 : 0.3, hi = wild ? 1e6 : 3.0;
  c.known = ArmParameters{r.log_range(lo, hi), r.log_range(lo, hi), r.log_range(lo, hi), r.log_range(lo, hi),
                          r.coin(0.1) ? 0.0 : r.range(0.0, 20.0)};
  if (r.coin(0.02)) c.known.l1 = 1e200;  // refused at construction (theta_k = Inf)
  c.jacobian_lengths = Vec2(r.log_range(lo, hi), r.log_range(lo, hi));
  c.alpha = r.log_range(1e-3, wild ? 1e6 : 200.0);
  c.K = Vec2(r.log_range(1e-3, wild ? 1e8 : 500.0), r.log_range(1e-3, wild ? 1e8 : 500.0));
  c.rho_mode = static_cast<RhoMode>(r.pick(2));
  c.rho = r.range(0.0, wild ? 1e6 : 50.0);
  c.xi_f0 = r.range(0.0, 10.0);
  c.xi_f1 = r.range(0.0, 10.0);
  c.xi_t = r.range(0.0, 10.0);
  c.robust_mode = static_cast<RobustMode>(r.pick(2));
  c.boundary_layer = r.log_range(1e-6, 1.0);
  c.Gamma = Mat5::Zero();
  for (int i = 0; i < 5; ++i) c.Gamma(i, i) = r.log_range(1e-6, wild ? 1e12 : 1e5);
  if (r.coin(0.2)) {  // a full SPD matrix
    Mat5 A;
    for (int i = 0; i < 25; ++i) A.data()[i] = r.range(-1.0, 1.0);
    c.Gamma += A * A.transpose();
  }
  if (r.coin(0.02)) c.Gamma(0, 0) = -1.0;  // refused for the adaptive laws
  c.projection = r.coin();
  for (int i = 0; i < 5; ++i) {
    c.P_min[i] = -r.log_range(1e-3, 1e3);
    c.P_max[i] = r.log_range(1e-3, 1e3);
    c.P_hat0[i] = r.range(c.P_min[i], c.P_max[i]);
  }
  c.torque_limit = r.coin(0.7);
  c.tau_max = Vec2(r.log_range(1e-3, 1e4), r.log_range(1e-3, 1e4));
  c.freeze_adaptation_when_saturated = r.coin();
  c.regressor = static_cast<RegressorForm>(r.coin(0.2) ? 1 : 0);
  c.qdd_filter_time_constant = r.coin() ? 0.0 : r.log_range(1e-4, 1.0);
  c.dt = r.log_range(1e-5, 0.05);
  c.singular_det = r.log_range(1e-4, 0.5);
  c.damping = r.log_range(1e-4, 1.0);
  c.input_limit = r.log_range(1.0, 1e12);
  c.Kp = Vec2(r.range(0.0, 1e3), r.range(0.0, 1e3));
  c.Kd = Vec2(r.range(0.0, 1e2), r.range(0.0, 1e2));
  c.fault_policy = static_cast<FaultPolicy>(r.pick(3));
  c.fault_damping = Vec2(r.range(0.0, 20.0), r.range(0.0, 20.0));
  c.fault_hold_time = r.range(0.0, 0.5);
  c.has_true_parameters = r.coin();
  c.theta_true = theta(ArmParameters{r.log_range(0.3, 3), r.log_range(0.3, 3), r.log_range(0.3, 3),
                                     r.log_range(0.3, 3), 9.8});
  return c;
}

double wild_value(Rng& r, double L) {
  switch (r.pick(9)) {
    case 0: return kNaN;
    case 1: return r.coin() ? kInf : -kInf;
    case 2: return r.range(-1.0, 1.0) * L;               // anywhere within the limit
    case 3: return (r.coin() ? 1 : -1) * L * (1 + 1e-12);  // just outside
    case 4: return (r.coin() ? 1 : -1) * L;                // on the limit
    case 5: return r.range(-1e-300, 1e-300);               // tiny
    case 6: return (r.coin() ? 1 : -1) * r.log_range(1e3, 1e300);
    case 7: return std::nextafter(0.0, 1.0);               // denormal
    default: return r.range(-10.0, 10.0);
  }
}

struct Counts {
  long configs = 0, refused = 0, steps = 0, faults = 0, nonfinite = 0, over_limit = 0, allocs = 0;
  long task_configs = 0, task_refused = 0, task_steps = 0, task_faults = 0, task_nonfinite = 0, task_over_limit = 0;
};

void fuzz_one(Rng& r, const ControllerConfig& cfg, long steps, Counts& n) {
  Controller c(cfg);
  // The generic N-joint controller (rac/task/) on the same arm and configuration, fed
  // the same inputs (slotine_li only: the printed regressor stays in rac::Controller).
  std::optional<TwoLinkTaskController> tc;
  if (cfg.regressor == RegressorForm::slotine_li) {
    ++n.task_configs;
    try {
      tc.emplace(make_two_link_task_controller(cfg));
    } catch (const std::invalid_argument&) {
      ++n.task_refused;
    }
  }
  ArmMeasurement<2> tm;
  const Path path = Path::circle(Vec2(r.range(0.5, 1.5), r.range(0.5, 1.5)), r.range(0.0, 0.5), r.range(0.0, 5.0));
  const double L = cfg.input_limit;
  Measurement m;
  Reference ref;
  Vec2 q(r.range(-3, 3), r.range(-3, 3));
  long allocs = 0;
#ifdef RAC_FUZZ_COUNT
  rac_alloc_count::start();
#endif
  for (long k = 0; k < steps; ++k) {
    ref = path(static_cast<double>(k) * cfg.dt);
    const int mode = r.pick(10);
    if (mode < 5) {  // near the path, small random motion
      q += Vec2(r.range(-0.01, 0.01), r.range(-0.01, 0.01));
      m.q = q;
      m.qd = Vec2(r.range(-2, 2), r.range(-2, 2));
      m.X = forward_kinematics(cfg.jacobian_lengths[0], cfg.jacobian_lengths[1], m.q);
    } else if (mode == 5) {  // near-singular elbow
      m.q = Vec2(r.range(-3, 3), r.coin() ? r.range(-1e-9, 1e-9) : 3.141592653589793 + r.range(-1e-9, 1e-9));
      m.qd = Vec2(r.range(-50, 50), r.range(-50, 50));
    } else {  // any field, any value
      Vec2* f[7] = {&m.q, &m.qd, &m.X, &m.X_dot, &ref.Xd, &ref.Xd_dot, &ref.Xd_ddot};
      const int hits = 1 + r.pick(3);
      for (int h = 0; h < hits; ++h) (*f[r.pick(7)])[r.pick(2)] = wild_value(r, L);
    }
    m.has_X_dot = r.coin(0.2);
    if (tc) {
      tm.q = m.q;
      tm.qd = m.qd;
      tm.has_position = true;
      tm.position.head<2>() = m.X;
      const auto& to = tc->step(tm, task_reference(ref));
      ++n.task_steps;
      if (status::is_fault(to.status)) ++n.task_faults;
      if (!all_finite(to.tau)) ++n.task_nonfinite;
      if (cfg.torque_limit && (std::abs(to.tau[0]) > cfg.tau_max[0] || std::abs(to.tau[1]) > cfg.tau_max[1]))
        ++n.task_over_limit;
    }
    const ControlOutput& o = c.step(m, ref);
    ++n.steps;
    if (status::is_fault(o.status)) ++n.faults;
    if (!all_finite(o.tau)) ++n.nonfinite;
    if (cfg.torque_limit && (std::abs(o.tau[0]) > cfg.tau_max[0] || std::abs(o.tau[1]) > cfg.tau_max[1])) ++n.over_limit;
    if (r.coin(0.001)) {
      c.reset();
      if (tc) tc->reset();
    }
    if (!all_finite(m.q) || m.q.cwiseAbs().maxCoeff() > 1e3) q = Vec2(r.range(-3, 3), r.range(-3, 3));
  }
#ifdef RAC_FUZZ_COUNT
  allocs = rac_alloc_count::stop();
#endif
  n.allocs += allocs;
}


// ---- N-joint arms: TaskController<ChainModel<N>, Task> ----------------------------------

struct ChainCounts {
  long configs = 0, refused = 0, steps = 0, faults = 0, nonfinite = 0, over_limit = 0, allocs = 0;
};

template <int N>
JointVec<N> random_q(Rng& r, const SerialChain<N>& arm) {
  JointVec<N> q;
  for (int i = 0; i < N; ++i) {
    const double lo = std::isfinite(arm.lower()[i]) ? arm.lower()[i] : -3.14159;
    const double hi = std::isfinite(arm.upper()[i]) ? arm.upper()[i] : 3.14159;
    q[i] = r.range(lo, hi);
  }
  return q;
}

// A configuration of the controller (valid in most draws; a few are refused by design).
template <class Config, int N>
Config random_task_config(Rng& r, const SerialChain<N>& nominal, int P, const JointVec<N>& q0) {
  constexpr int M = Config::VecM::RowsAtCompileTime;
  Config c(P);
  c.law = static_cast<Law>(r.pick(5));
  const bool wild = r.coin(0.15);
  c.alpha = r.log_range(1e-2, wild ? 1e5 : 100.0);
  for (int i = 0; i < N; ++i) c.K[i] = r.log_range(1e-3, wild ? 1e6 : 300.0);
  c.K_full = r.coin(0.3);
  if (c.K_full) {
    ChainData<N> d;
    JointMat<N> Mk;
    crba(nominal, d, q0, Mk);
    c.K_matrix = r.log_range(1.0, wild ? 1e5 : 300.0) * Mk + 1e-3 * JointMat<N>::Identity();
    if (r.coin(0.03)) c.K_matrix(0, 1) += 1.0;  // not symmetric: refused
  }
  c.rho_mode = static_cast<RhoMode>(r.pick(2));
  c.rho = r.range(0.0, wild ? 1e5 : 20.0);
  c.xi_f0 = r.range(0.0, 5.0);
  c.xi_f1 = r.range(0.0, 5.0);
  c.xi_t = r.range(0.0, 5.0);
  c.robust_mode = static_cast<RobustMode>(r.pick(2));
  c.boundary_layer = r.log_range(1e-6, 1.0);
  c.Gamma.setZero();
  for (int i = 0; i < P; ++i) c.Gamma(i, i) = r.log_range(1e-6, wild ? 1e9 : 1e3);
  if (r.coin(0.15)) {  // a full SPD matrix
    Eigen::MatrixXd A(P, P);
    for (Eigen::Index i = 0; i < A.size(); ++i) A.data()[i] = r.range(-1.0, 1.0);
    c.Gamma += A * A.transpose();
  }
  if (r.coin(0.02)) c.Gamma(0, 0) = -1.0;  // refused for the adaptive laws
  c.projection = r.coin();
  for (int i = 0; i < P; ++i) {
    c.P_min[i] = -r.log_range(1e-3, 1e3);
    c.P_max[i] = r.log_range(1e-3, 1e3);
    c.P_hat0[i] = r.range(c.P_min[i], c.P_max[i]);
  }
  c.torque_limit = r.coin(0.7);
  for (int i = 0; i < N; ++i) c.tau_max[i] = r.log_range(1e-3, 1e3);
  c.freeze_adaptation_when_saturated = r.coin();
  c.dt = r.log_range(1e-5, 0.05);
  c.singular_threshold = r.log_range(1e-6, 0.5);
  c.damping = r.log_range(1e-4, 1.0);
  c.input_limit = r.log_range(1.0, 1e12);
  for (int i = 0; i < M; ++i) {
    c.Kp[i] = r.range(0.0, 1e3);
    c.Kd[i] = r.range(0.0, 1e2);
  }
  c.fault_policy = static_cast<FaultPolicy>(r.pick(3));
  for (int i = 0; i < N; ++i) c.fault_damping[i] = r.range(0.0, 20.0);
  c.fault_hold_time = r.range(0.0, 0.5);
  c.posture_gain = r.coin(0.2) ? 0.0 : r.log_range(1e-2, 50.0);
  c.q_posture = q0;
  return c;
}

// A reference near the tip pose of q (position, orientation and their rates).
template <int N>
TaskReference reference_near(Rng& r, const SerialChain<N>& arm, ChainData<N>& d, const JointVec<N>& q) {
  forward_kinematics(arm, d, q);
  TaskReference ref;
  ref.p = d.oMtip.p + Eigen::Vector3d(r.range(-0.02, 0.02), r.range(-0.02, 0.02), r.range(-0.02, 0.02));
  ref.R = d.oMtip.R;
  for (int i = 0; i < 3; ++i) {
    ref.p_dot[i] = r.range(-1.0, 1.0);
    ref.p_ddot[i] = r.range(-10.0, 10.0);
    ref.omega[i] = r.range(-2.0, 2.0);
    ref.omega_dot[i] = r.range(-20.0, 20.0);
  }
  return ref;
}

// Singular joint configurations of the two arms (within 1e-9 rad).
template <int N>
void make_singular(Rng& r, JointVec<N>& q) {
  auto near = [&](double v) { return v + r.range(-1e-9, 1e-9); };
  if constexpr (N == 7) {  // Panda: elbow stretched (q4 = 0), or upright (axes 1, 3, 5, 7 aligned)
    q[3] = near(0.0);
    if (r.coin()) q[1] = near(0.0), q[5] = near(0.0);
  } else {  // UR5: wrist (q5 = 0: axes 4 and 6 aligned) or elbow stretched (q3 = 0)
    if (r.coin()) q[4] = near(0.0);
    else q[2] = near(0.0);
    if (r.coin(0.3)) q[4] = near(3.141592653589793);
  }
}

template <int N, template <class> class TaskT>
void fuzz_chain(Rng& r, const SerialChain<N>& arm, long configs, long steps, ChainCounts& n) {
  using Ctrl = TaskController<ChainModel<N>, TaskT>;
  using Config = typename Ctrl::Config;
  ChainData<N> d;
  for (long ic = 0; ic < configs; ++ic) {
    ++n.configs;
    const SerialChain<N> nominal = arm.scaled(r.log_range(0.3, 3.0));
    const Unknown unknown = r.coin(0.15) ? Unknown::all_links : Unknown::payload;
    const int P = unknown == Unknown::payload ? 10 : 10 * N;
    JointVec<N> q = random_q(r, arm);
    const Config cfg = random_task_config<Config>(r, nominal, P, q);
    std::optional<Ctrl> c;
    try {
      c.emplace(ChainModel<N>(nominal, unknown), cfg);
    } catch (const std::invalid_argument&) {
      ++n.refused;
      continue;
    }
    const double L = cfg.input_limit;
    typename Ctrl::Measurement m;
    m.q = q;
    TaskReference ref = reference_near(r, arm, d, q);
    long allocs = 0;
#ifdef RAC_FUZZ_COUNT
    rac_alloc_count::start();
#endif
    for (long k = 0; k < steps; ++k) {
      const int mode = r.pick(10);
      if (mode < 5) {  // near the current pose, small random motion
        for (int i = 0; i < N; ++i) q[i] += r.range(-0.01, 0.01);
        m.q = q;
        for (int i = 0; i < N; ++i) m.qd[i] = r.range(-2.0, 2.0);
        ref = reference_near(r, arm, d, q);
        m.has_position = r.coin(0.3);
        if (m.has_position) m.position = ref.p + Eigen::Vector3d::Constant(r.range(-1e-3, 1e-3));
      } else if (mode == 5) {  // singular pose, fast joints, sometimes a reference out of reach
        make_singular(r, q);
        m.q = q;
        for (int i = 0; i < N; ++i) m.qd[i] = r.range(-50.0, 50.0);
        ref = reference_near(r, arm, d, q);
        if (r.coin(0.3)) ref.p = Eigen::Vector3d(r.range(-10, 10), r.range(-10, 10), r.range(-10, 10));
      } else if (mode == 6) {  // an orientation reference that is not a rotation (entries within +-1)
        for (int i = 0; i < 9; ++i) ref.R.data()[i] = r.coin(0.2) ? 0.0 : r.range(-1.0, 1.0);
      } else {  // any field, any value
        const int hits = 1 + r.pick(3);
        for (int h = 0; h < hits; ++h) {
          switch (r.pick(9)) {
            case 0: m.q[r.pick(N)] = wild_value(r, L); break;
            case 1: m.qd[r.pick(N)] = wild_value(r, L); break;
            case 2: m.has_position = true; m.position[r.pick(3)] = wild_value(r, L); break;
            case 3: ref.p[r.pick(3)] = wild_value(r, L); break;
            case 4: ref.p_dot[r.pick(3)] = wild_value(r, L); break;
            case 5: ref.p_ddot[r.pick(3)] = wild_value(r, L); break;
            case 6: ref.omega[r.pick(3)] = wild_value(r, L); break;
            case 7: ref.omega_dot[r.pick(3)] = wild_value(r, L); break;
            default: ref.R.data()[r.pick(9)] = wild_value(r, 1.0); break;
          }
        }
      }
      const auto& o = c->step(m, ref);
      ++n.steps;
      if (status::is_fault(o.status)) ++n.faults;
      if (!all_finite(o.tau)) ++n.nonfinite;
      if (cfg.torque_limit && (o.tau.cwiseAbs().array() > cfg.tau_max.array()).any()) ++n.over_limit;
      if (r.coin(0.001)) c->reset();
      if (!all_finite(m.q) || m.q.cwiseAbs().maxCoeff() > 1e3) q = random_q(r, arm);
    }
#ifdef RAC_FUZZ_COUNT
    allocs = rac_alloc_count::stop();
#endif
    n.allocs += allocs;
  }
}

void print_chain(const char* what, const ChainCounts& n) {
  std::printf("  %s: %ld configurations (%ld refused), %ld steps, %ld fault steps; non-finite torques %ld, torques "
              "over the limit %ld, allocations %s%ld\n",
              what, n.configs, n.refused, n.steps, n.faults, n.nonfinite, n.over_limit,
#ifdef RAC_FUZZ_COUNT
              "",
#else
              "(not counted) ",
#endif
              n.allocs);
}

}  // namespace

int main(int argc, char** argv) {
  long configs = 400, steps = 1500, chain_configs = -1;
  std::uint64_t seed = 20101;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--configs")) configs = std::atol(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--chain-configs")) chain_configs = std::atol(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--steps")) steps = std::atol(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--seed")) seed = std::strtoull(argv[i + 1], nullptr, 10);
  }
  Rng r{seed};
  Counts n;
  for (long i = 0; i < configs; ++i) {
    const ControllerConfig cfg = random_config(r);
    ++n.configs;
    try {
      Controller probe(cfg);
    } catch (const std::invalid_argument&) {
      ++n.refused;
      continue;
    }
    fuzz_one(r, cfg, steps, n);
  }
  std::printf("fuzz_controller seed %llu: %ld configurations (%ld refused by validation), %ld steps, %ld fault "
              "steps; non-finite torques %ld, torques over the limit %ld, allocations %s%ld\n",
              static_cast<unsigned long long>(seed), n.configs, n.refused, n.steps, n.faults, n.nonfinite,
              n.over_limit,
#ifdef RAC_FUZZ_COUNT
              "",
#else
              "(not counted) ",
#endif
              n.allocs);
  std::printf("  TaskController<TwoLinkModel, PlanarPosition>: %ld configurations (%ld refused), %ld steps, %ld fault "
              "steps; non-finite torques %ld, torques over the limit %ld (allocations counted with the above)\n",
              n.task_configs, n.task_refused, n.task_steps, n.task_faults, n.task_nonfinite, n.task_over_limit);
  // The N-joint arms, on their own random stream (the two-link figures above unchanged).
  if (chain_configs < 0) chain_configs = std::max(1L, configs / 10);
  Rng rc{seed ^ 0x5EED0C4A1Aull};
  ChainCounts panda, ur5;
  fuzz_chain<7, Position3>(rc, SerialChain<7>(robots::panda()), chain_configs, steps, panda);
  fuzz_chain<6, Pose6>(rc, SerialChain<6>(robots::ur5()), chain_configs, steps, ur5);
  print_chain("TaskController<ChainModel<7>, Position3> (Panda)", panda);
  print_chain("TaskController<ChainModel<6>, Pose6> (UR5)", ur5);
  for (const ChainCounts* c : {&panda, &ur5}) {
    CHECK(c->nonfinite == 0);
    CHECK(c->over_limit == 0);
    CHECK(c->allocs == 0);
    CHECK(c->steps > 0);
    CHECK(c->faults > 0);
    CHECK(c->refused < c->configs);
  }
  CHECK(n.nonfinite == 0);
  CHECK(n.over_limit == 0);
  CHECK(n.task_nonfinite == 0);
  CHECK(n.task_over_limit == 0);
  CHECK(n.task_steps > 0);
  CHECK(n.allocs == 0);
  CHECK(n.refused < n.configs);
  CHECK(n.faults > 0);  // the fault path was exercised
  return rac_test::finish("fuzz_controller");
}

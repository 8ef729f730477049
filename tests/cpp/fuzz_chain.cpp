// tests/cpp/fuzz_chain.cpp: a seeded random driver over the N-joint surface in C++
// (issue 22; docs/faults.md, "Fuzzing and sanitizers"), the joint count chosen at run
// time (kDynamicJoints) as the bindings and a URDF loaded at run time use it:
//  1. descriptions: the Panda's and the UR5's, broken at random (NaN, inf, 1e300,
//     negative, zero in inertias, placements, axes, limits, effort, friction, gravity,
//     the tip, the inertia tolerance; too many or no joints). Rule: SerialChain's
//     constructor either builds a model or throws std::invalid_argument, nothing else.
//  2. the algorithms (RNEA, CRBA, ABA, forward_dynamics_crba, the tip Jacobian and bias
//     acceleration, gravity, Coriolis, Y_sl) on every model built, at random states.
//     Rule: at a finite state of moderate size (|q| <= 10 rad, |qd| <= 50 rad/s,
//     |qdd|, |tau| <= 1e4) every output is finite; at a hostile state (NaN, inf, 1e300,
//     denormals in any entry) any output is allowed (the Python rac.Arm refuses a
//     non-finite result naming the call), but nothing reads out of bounds or is
//     undefined behaviour (the sanitizers' part) and nothing allocates.
//  3. the load identifier (rac/adaptation/load_identifier.hpp) fed a motion with hostile
//     samples mixed in (NaN, inf, 1e300 in q, qd or tau, repeated samples, fault status
//     words, zeroed readings). Rule: its estimate and covariance stay finite, its
//     payload is finite, and update() allocates nothing.
//  4. short closed loops (ChainTaskSimulation) of random scenarios: panda_payload and
//     ur5_pose with random sensor noise, encoder, delay, dropout, payload (mass, time,
//     release), identifier on or off, nominal scale. Rule: refused with
//     std::invalid_argument or run; every logged torque finite and within the effort
//     limit; run() allocates nothing.
// Allocations are counted with alloc_count.hpp except under ASan (RAC_FUZZ_COUNT).
// CTest runs a short pass (fuzz_chain_short); the long run is
//   fuzz_chain --descriptions 4000 --states 50 --identifier 200 --loops 200 --seed 1
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

#include "check.hpp"
#include "fuzz_rng.hpp"
#include "rac/task/scenarios.hpp"

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define RAC_FUZZ_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define RAC_FUZZ_ASAN 1
#endif
#if !defined(RAC_FUZZ_ASAN) && defined(__GLIBC__)
#include "alloc_count.hpp"  // after the library's headers (it declares the allocation functions)
#define RAC_FUZZ_COUNT 1
#endif

using namespace rac;

namespace {

constexpr int D = kDynamicJoints;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

using rac_test::Rng;

/// A hostile value: NaN, +-inf, +-1e300, a denormal, -0, 0, or a huge negative.
double hostile(Rng& r) {
  static const double v[] = {kNaN, kInf, -kInf, 1e300, -1e300, 4.9e-324, -0.0, 0.0, -1e6, 1e308};
  return v[r.pick(10)];
}

void alloc_start() noexcept {
#ifdef RAC_FUZZ_COUNT
  rac_alloc_count::start();
#endif
}
long alloc_stop() noexcept {
#ifdef RAC_FUZZ_COUNT
  return rac_alloc_count::stop();
#else
  return 0;
#endif
}

// ---- 1. descriptions ----

std::string g_edits;  ///< the edits of the last broken description (printed with a failure)

void break_description(Rng& r, ChainDescription& d) {
  g_edits.clear();
  const int edits = 1 + r.pick(3);
  for (int e = 0; e < edits; ++e) {
    const int n = static_cast<int>(d.joints.size());
    if (n == 0) return;
    JointDescription& j = d.joints[static_cast<std::size_t>(r.pick(n))];
    const int kind = r.pick(14);
    g_edits += std::to_string(kind) + " ";
    switch (kind) {
      case 0: j.inertia[r.pick(10)] = hostile(r); break;
      case 1: j.inertia[0] = -r.range(0.0, 2.0); break;                       // negative mass
      case 2: j.inertia[4 + r.pick(6)] = r.range(-1.0, 1.0); break;           // a non-physical inertia
      case 3: j.placement.p[r.pick(3)] = hostile(r); break;
      case 4: j.placement.R(r.pick(3), r.pick(3)) = r.coin() ? hostile(r) : r.range(-2.0, 2.0); break;
      case 5: j.axis = r.coin() ? Eigen::Vector3d::Zero() : Eigen::Vector3d(hostile(r), 0.0, 1.0); break;
      case 6: std::swap(j.lower, j.upper); j.lower += 1.0; break;             // lower > upper
      case 7: j.effort = r.coin() ? 0.0 : -1.0; break;
      case 8: (r.coin() ? j.damping : j.friction) = r.coin() ? -1.0 : hostile(r); break;
      case 9: d.gravity[r.pick(3)] = hostile(r); break;
      case 10: d.tip.p[r.pick(3)] = hostile(r); break;
      case 11: d.inertia_tolerance = r.coin() ? -0.5 : (r.coin() ? 1.0 : kNaN); break;
      case 12: d.joints.resize(static_cast<std::size_t>(r.pick(n + 1))); break;  // truncated (maybe empty)
      case 13:  // too many joints: the first repeated up to kMaxJoints + 1
        while (static_cast<int>(d.joints.size()) <= kMaxJoints) d.joints.push_back(d.joints.front());
        break;
    }
  }
}

struct Counts {
  long built = 0, refused = 0, other = 0;
  long calls = 0, finite_calls = 0, finite_bad = 0, hostile_calls = 0, hostile_nonfinite = 0, allocs = 0;
  long id_runs = 0, id_samples = 0, id_bad = 0, id_faulted = 0, id_stale = 0, id_allocs = 0;
  long loops = 0, loops_refused = 0, loop_steps = 0, loop_bad = 0, loop_over = 0, loop_diverged = 0, loop_allocs = 0;
};

// ---- 2. the algorithms ----

template <class Vec>
void fill_state(Rng& r, Vec& v, double scale, bool hostile_entries) {
  for (int i = 0; i < v.size(); ++i) v[i] = r.range(-scale, scale);
  if (hostile_entries) {
    const int k = 1 + r.pick(static_cast<int>(v.size()));
    for (int e = 0; e < k; ++e) v[r.pick(static_cast<int>(v.size()))] = hostile(r);
  }
}

void fuzz_algorithms(Rng& r, const SerialChain<D>& model, long states, Counts& c) {
  ChainData<D> data(model);
  const int n = model.dof();
  JointVec<D> q(n), qd(n), qdd(n), tau(n);
  JointMat<D> M(n, n), C(n, n);
  ChainJacobian<D> J(6, n);
  ChainRegressor<D> Y(n, 10 * n);
  for (long s = 0; s < states; ++s) {
    const bool bad = r.coin(0.5);
    fill_state(r, q, 10.0, bad && r.coin());
    fill_state(r, qd, 50.0, bad && r.coin());
    fill_state(r, qdd, 1e4, bad && r.coin());
    fill_state(r, tau, 1e4, bad && r.coin());
    // moderate: every entry finite and within the bounds drawn above (1e300 is finite, not moderate)
    // (allFinite first: Eigen's maxCoeff may skip a NaN)
    const bool hostile_state = !(q.allFinite() && qd.allFinite() && qdd.allFinite() && tau.allFinite() &&
                                 q.cwiseAbs().maxCoeff() <= 10.0 && qd.cwiseAbs().maxCoeff() <= 50.0 &&
                                 qdd.cwiseAbs().maxCoeff() <= 1e4 && tau.cwiseAbs().maxCoeff() <= 1e4);
    alloc_start();
    unsigned ok = 0;  // bit i: output i finite (rnea, crba, aba, fd_crba, J, bias, g, C, Y)
    ok |= unsigned(rnea(model, data, q, qd, qdd).allFinite()) << 0;
    crba(model, data, q, M);
    ok |= unsigned(M.allFinite()) << 1;
    ok |= unsigned(aba(model, data, q, qd, tau).allFinite()) << 2;
    ok |= unsigned(forward_dynamics_crba(model, data, q, qd, tau).allFinite()) << 3;
    tip_jacobian(model, data, q, J);
    ok |= unsigned(J.allFinite()) << 4;
    ok |= unsigned(tip_bias_acceleration(model, data, q, qd).allFinite()) << 5;
    ok |= unsigned(gravity_torque(model, data, q).allFinite()) << 6;
    coriolis_matrix(model, data, q, qd, C);
    ok |= unsigned(C.allFinite()) << 7;
    regressor_slotine_li(model, data, q, qd, qd, qdd, Y);
    ok |= unsigned(Y.allFinite()) << 8;
    const bool finite = ok == 0x1FFu;
    c.allocs += alloc_stop();
    c.calls += 9;
    if (hostile_state) {
      ++c.hostile_calls;
      c.hostile_nonfinite += !finite;
    } else {
      ++c.finite_calls;
      if (!finite && c.finite_bad++ < 5)
        std::printf("  non-finite output at a moderate state of %s (|q| %.3g, |qd| %.3g; edits %s; finite mask %x)\n",
                    model.name().c_str(), q.cwiseAbs().maxCoeff(), qd.cwiseAbs().maxCoeff(), g_edits.c_str(), ok);
    }
  }
}

void fuzz_descriptions(Rng& r, long count, long states, Counts& c) {
  const ChainDescription arms[2] = {robots::panda(), robots::ur5()};
  for (long i = 0; i < count; ++i) {
    ChainDescription d = arms[r.pick(2)];
    const bool intact = r.coin(0.15);
    g_edits = "none";
    if (!intact) break_description(r, d);
    try {
      const SerialChain<D> model(d);
      ++c.built;
      fuzz_algorithms(r, model, states, c);
    } catch (const std::invalid_argument&) {
      ++c.refused;
      CHECK(!intact);
    } catch (...) {
      ++c.other;
    }
  }
}

// ---- 3. the load identifier ----

void fuzz_identifier(Rng& r, long runs, Counts& c) {
  const SerialChain<D> nominal = SerialChain<D>(robots::panda()).scaled(0.8);
  const int n = nominal.dof();
  ChainData<D> data(nominal);
  for (long k = 0; k < runs; ++k) {
    adaptation::LoadIdentifierConfig cfg;
    cfg.decimation = 1 + r.pick(3);
    cfg.arm_time = r.range(0.0, 0.2);
    cfg.start_unloaded = r.coin();
    cfg.confirm_time = r.coin(0.3) ? 0.0 : r.range(0.0, 0.2);
    cfg.detect_samples = 1 + r.pick(10);
    adaptation::LoadIdentifier<D> id(nominal, cfg);
    JointVec<D> q(n), qd(n), qdd(n), tau(n), tau_prev = JointVec<D>::Zero(n);
    JointVec<D> q_last = JointVec<D>::Zero(n), qd_last = JointVec<D>::Zero(n);
    const double w = r.range(0.5, 3.0);
    bool ok = true;
    int last_case = -1;
    for (int s = 0; s < 600; ++s) {
      const double t = 1e-3 * s;
      for (int i = 0; i < n; ++i) {  // a smooth motion, its torque by RNEA (plus a load after 0.3 s)
        q[i] = 0.3 * std::sin(w * t + i);
        qd[i] = 0.3 * w * std::cos(w * t + i);
        qdd[i] = -0.3 * w * w * std::sin(w * t + i);
      }
      tau = rnea(nominal, data, q, qd, qdd);
      if (t > 0.3) tau *= 1.2;
      std::uint32_t st = status::kOk;
      JointVec<D> qm = q, qdm = qd, tm = tau_prev;
      last_case = r.pick(12);
      switch (last_case) {
        case 0: qm[r.pick(n)] = hostile(r); break;
        case 1: qdm[r.pick(n)] = hostile(r); break;
        case 2: tm[r.pick(n)] = hostile(r); break;
        case 3: qm = q_last; qdm = qd_last; break;         // a repeated (frozen) sample
        case 4: qm.setZero(); qdm.setZero(); break;        // zeroed
        case 5: st = 1u << r.pick(10); break;              // any status bit, a fault or not
        case 6: qm[r.pick(n)] += 1e7; st = status::kFaultRange; break;
        default: break;
      }
      alloc_start();
      id.update(qm, qdm, tm, st);
      c.id_allocs += alloc_stop();
      ++c.id_samples;
      const bool fine = id.estimate().allFinite() && id.covariance().allFinite() && id.payload().allFinite();
      if (!fine && ok && c.id_bad < 3)
        std::printf("  identifier: non-finite after sample %d (case %d: estimate %d, covariance %d, payload %d; "
                    "|q| %.3g |qd| %.3g |tau| %.3g status %u)\n",
                    s, last_case, int(id.estimate().allFinite()), int(id.covariance().allFinite()),
                    int(id.payload().allFinite()), qm.cwiseAbs().maxCoeff(), qdm.cwiseAbs().maxCoeff(),
                    tm.cwiseAbs().maxCoeff(), st);
      if (!fine && ok && c.id_bad < 3) {
        const auto x = id.estimate();
        std::printf("    raw payload block:");
        for (int i = 0; i < 10; ++i) std::printf(" %.3g", x[id.payload_index() + i]);
        std::printf("  chi2 %.3g\n", id.chi2());
      }
      ok &= fine;
      q_last = qm;
      qd_last = qdm;
      tau_prev = tau;
    }
    ++c.id_runs;
    c.id_bad += !ok;
    c.id_faulted += static_cast<long>(id.faulted_samples());
    c.id_stale += static_cast<long>(id.stale_samples());
  }
}

// ---- 4. closed loops ----

template <int N, template <class> class TaskT>
void fuzz_loop(Rng& r, ChainTaskScenario<N, TaskT> base, Counts& c) {
  base.duration = r.range(0.05, 0.4);
  JointSensor& s = base.sensor;
  if (r.coin()) s.q_noise_std = r.coin() ? r.range(0.0, 1e-4) : (r.coin() ? hostile(r) : -1e-5);
  if (r.coin()) s.qd_noise_std = r.range(0.0, 1e-2);
  if (r.coin()) s.encoder_resolution = r.range(0.0, 1e-4);
  if (r.coin(0.3)) s.velocity = VelocitySource::difference;
  if (r.coin(0.3)) s.estimator = static_cast<JointEstimator>(r.pick(3));
  if (r.coin(0.3)) s.x_noise_std = r.range(0.0, 1e-3);
  if (r.coin(0.4)) s.delay_samples = r.pick(r.coin(0.9) ? 4 : 100000);
  if (r.coin(0.3)) {
    s.dropout_start = r.range(0.0, base.duration);
    s.dropout_duration = r.range(0.0, 0.05);
    s.dropout_joints = r.coin();
  }
  s.seed = r.next();
  if (r.coin(0.5)) {
    base.payload_enabled = true;
    base.payload[0] = r.coin(0.9) ? r.range(0.0, 4.0) : hostile(r);
    base.payload_time = r.range(0.0, base.duration);
    if (r.coin(0.3)) base.payload_release_time = base.payload_time + r.range(0.0, 0.1);
  }
  base.identify = r.coin();
  if (r.coin(0.2)) base.nominal_scale = r.coin() ? r.range(0.3, 1.5) : hostile(r);
  ++c.loops;
  try {
    ChainTaskSimulation<D, TaskT> sim(with_dynamic_joints(base));
    alloc_start();
    const ChainTaskLog& L = sim.run();
    c.loop_allocs += alloc_stop();
    const JointVec<D> effort = effort_or_default(sim.truth());
    const int n = L.dof;
    for (std::size_t k = 0; k < L.n; ++k)
      for (int i = 0; i < n; ++i) {
        const double t = L.tau[static_cast<std::size_t>(n) * k + static_cast<std::size_t>(i)];
        c.loop_bad += !std::isfinite(t);
        c.loop_over += std::fabs(t) > effort[i] * (1.0 + 1e-12);
      }
    c.loop_steps += static_cast<long>(L.n);
    c.loop_diverged += L.diverged;
  } catch (const std::invalid_argument&) {
    ++c.loops_refused;
  } catch (...) {
    ++c.other;
  }
}

}  // namespace

int main(int argc, char** argv) {
  long descriptions = 300, states = 20, identifier = 20, loops = 16;
  std::uint64_t seed = 22;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--descriptions")) descriptions = std::atol(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--states")) states = std::atol(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--identifier")) identifier = std::atol(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--loops")) loops = std::atol(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--seed")) seed = std::strtoull(argv[i + 1], nullptr, 10);
  }
  Rng r{seed};
  Counts c;
  fuzz_descriptions(r, descriptions, states, c);
  fuzz_identifier(r, identifier, c);
  for (long k = 0; k < loops; ++k) {
    if (r.coin()) fuzz_loop(r, panda_payload_scenario(), c);
    else fuzz_loop(r, ur5_pose_scenario(), c);
  }
  std::printf("fuzz_chain seed %llu: descriptions %ld built, %ld refused (std::invalid_argument), %ld other exceptions\n",
              static_cast<unsigned long long>(seed), c.built, c.refused, c.other);
  std::printf("  algorithms: %ld calls at %ld moderate states (non-finite outputs %ld) and %ld hostile states "
              "(non-finite outputs %ld, allowed); allocations %s%ld\n",
              c.calls, c.finite_calls, c.finite_bad, c.hostile_calls, c.hostile_nonfinite,
#ifdef RAC_FUZZ_COUNT
              "",
#else
              "(not counted) ",
#endif
              c.allocs);
  std::printf("  load identifier: %ld runs, %ld samples (%ld faulted, %ld stale skipped); runs with a non-finite "
              "estimate %ld; allocations %ld\n",
              c.id_runs, c.id_samples, c.id_faulted, c.id_stale, c.id_bad, c.id_allocs);
  std::printf("  closed loops: %ld scenarios (%ld refused), %ld steps, diverged %ld; non-finite torques %ld, over the "
              "effort limit %ld; allocations in run() %ld\n",
              c.loops, c.loops_refused, c.loop_steps, c.loop_diverged, c.loop_bad, c.loop_over, c.loop_allocs);
  CHECK(c.other == 0);
  CHECK(c.built > 0 && c.refused > 0);
  CHECK(c.finite_calls > 0 && c.hostile_calls > 0);
  CHECK(c.finite_bad == 0);
  CHECK(c.allocs == 0);
  CHECK(c.id_bad == 0);
  CHECK(c.id_allocs == 0);
  CHECK(c.id_faulted > 0 && c.id_stale > 0);
  CHECK(c.loop_steps > 0);
  CHECK(c.loop_bad == 0);
  CHECK(c.loop_over == 0);
  CHECK(c.loop_allocs == 0);
  return rac_test::finish("fuzz_chain");
}

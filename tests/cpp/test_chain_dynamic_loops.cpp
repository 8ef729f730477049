// tests/cpp/test_chain_dynamic_loops.cpp: the closed-loop half of test_chain_dynamic
// (its own translation unit, so that the two halves compile in parallel): panda_payload
// (Position3, with the load identifier) and ur5_pose (Pose6) with N = kDynamicJoints
// against the fixed-N runs, and the allocations of the dynamic TaskController::step and
// ChainTaskSimulation::run (counted by alloc_count.hpp, included by the other half).
#include <algorithm>
#include <cstdio>
#include <type_traits>
#include <vector>

#include "check.hpp"

#include "rac/task/scenarios.hpp"

// The allocation counter of alloc_count.hpp, wrapped in test_chain_dynamic.cpp.
void dynamic_alloc_start() noexcept;
long dynamic_alloc_stop() noexcept;

using namespace rac;

namespace {

constexpr int D = kDynamicJoints;
double volatile g_sink = 0.0;

// ---- the closed loops ----

double vec_rel(const std::vector<double>& a, const std::vector<double>& b, bool& bitwise) {
  if (a.size() != b.size()) {
    bitwise = false;
    return INFINITY;
  }
  double num = 0.0, den = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    num = std::max(num, std::abs(a[i] - b[i]));
    den = std::max(den, std::abs(b[i]));
    bitwise &= a[i] == b[i];
  }
  return num / std::max(den, 1e-300);
}

template <int N, template <class> class TaskT>
void compare_closed_loop(const ChainTaskScenario<N, TaskT>& fsc, double duration, const char* name) {
  ChainTaskScenario<N, TaskT> f = fsc;
  f.duration = duration;
  const ChainTaskScenario<D, TaskT> d = with_dynamic_joints(f);  // rac/task/chain_simulation.hpp
  ChainTaskSimulation<N, TaskT> fs(f);
  ChainTaskSimulation<D, TaskT> ds(d);
  CHECK_EQ_INT(ds.scenario().substeps, fs.scenario().substeps);
  const ChainTaskLog& lf = fs.run();
  dynamic_alloc_start();
  const ChainTaskLog& ld = ds.run();
  const long allocs = dynamic_alloc_stop();
  CHECK_MSG(allocs == 0, "allocations in ChainTaskSimulation<kDynamicJoints>::run: %.0f (N = %.0f)", double(allocs),
            double(N));
  CHECK_EQ_INT(ld.n, lf.n);
  CHECK_EQ_INT(ld.dof, lf.dof);
  CHECK_EQ_INT(ld.num_parameters, lf.num_parameters);
  CHECK(!lf.diverged && !ld.diverged);
  CHECK_EQ_INT(ld.status_union, lf.status_union);
  bool bitwise = true;
  const double eq = vec_rel(ld.q, lf.q, bitwise), etau = vec_rel(ld.tau, lf.tau, bitwise),
               eP = vec_rel(ld.P_hat, lf.P_hat, bitwise), ep = vec_rel(ld.e_p, lf.e_p, bitwise),
               eid = vec_rel(ld.payload_id, lf.payload_id, bitwise);
  CHECK_LE(eq, 1e-12);
  CHECK_LE(etau, 1e-12);
  CHECK_LE(eP, 1e-12);
  CHECK_LE(eid, 1e-12);
  CHECK_EQ_INT(ld.load_events.size(), lf.load_events.size());
  std::printf("  %s (%.1f s, %zu rows): dynamic vs fixed N = %d: q %.2g, tau %.2g, P_hat %.2g, e_p %.2g, payload_id %.2g "
              "(%s); allocations in run() %ld\n",
              name, duration, lf.n, N, eq, etau, eP, ep, eid, bitwise ? "bitwise" : "not bitwise", allocs);

  // TaskController::step alone: the dynamic controller, counted over 200 periods
  auto& c = ds.controller();
  c.reset();
  typename std::decay_t<decltype(c)>::Measurement m;
  m.q = d.q0;
  m.qd = JointVec<D>::Zero(ds.truth().dof());
  const TaskReference r0 = d.path(0.0);
  (void)c.step(m, r0);
  dynamic_alloc_start();
  double acc = 0.0;
  for (int k = 0; k < 200; ++k) {
    const TaskReference r = d.path(1e-3 * k);
    m.q[0] += 1e-5;
    acc += c.step(m, r).tau.sum();
  }
  // a faulted step (NaN) and a wrongly sized measurement take the safe torque
  m.q[0] = NAN;
  acc += double(c.step(m, r0).status);
  m.q[0] = d.q0[0];
  const auto good_q = m.q;
  m.q.resize(ds.truth().dof() - 1);
  const std::uint32_t st = c.step(m, r0).status;
  m.q = good_q;
  const long sa = dynamic_alloc_stop();
  g_sink = g_sink + acc;
  CHECK((st & status::kFaultRange) != 0);
  CHECK_EQ_INT(c.output().tau.size(), ds.truth().dof());
  CHECK_MSG(sa == 0, "allocations in TaskController<ChainModel<kDynamicJoints>>::step: %.0f (N = %.0f)", double(sa),
            double(N));
  std::printf("  %s: allocations in 202 dynamic TaskController steps (one faulted, one wrongly sized) %ld\n", name, sa);
}

}  // namespace

// The composite law on the Panda (panda_identify_scenario, 60 s): the tracking claim
// with the parameter box off, and the base parameters of theta_k + P_hat against the
// truth's: every one of the 43 within 10 % (the smallest, 1.2e-4 kg m^2, is the marginal
// one: docs/adaptation.md), those of magnitude >= 0.02 (SI units) within 2 %, the
// estimate nearer the truth than the nominal model in norm by 10x, and the excitation
// inside every joint's position and velocity limits (the run is one a real Panda can make).
void identify_outcome() {
  auto sc = panda_identify_scenario();
  ChainTaskSimulation<7, Position3> sim(sc);
  const auto& L = sim.run();
  CHECK(!L.diverged);
  double emax = 0.0;
  for (std::size_t k = 0; k < L.n; ++k)
    if (L.t[k] >= 1.0) emax = std::max(emax, Eigen::Map<const Eigen::Vector3d>(&L.e_p[3 * k]).norm());
  CHECK_LE(emax, 1e-3);
  const SerialChain<7> truth(sc.arm), nominal = sc.nominal_model();
  double margin = INFINITY;  // the smallest distance of any joint to its limits over the run [rad]
  for (std::size_t k = 0; k < L.n; ++k)
    for (int i = 0; i < 7; ++i)
      margin = std::min({margin, L.q[7 * k + i] - truth.lower()[i], truth.upper()[i] - L.q[7 * k + i]});
  CHECK(margin > 0.0);
  double speed = 0.0;  // the largest |qd_i| / velocity limit_i over the run
  for (std::size_t k = 0; k < L.n; ++k)
    for (int i = 0; i < 7; ++i) speed = std::max(speed, std::abs(L.qd[7 * k + i]) / truth.velocity_limit()[i]);
  CHECK_LE(speed, 1.0);
  const BaseParameters<7> bp(truth, 200);
  const ChainParams<7> est = nominal.parameters() + Eigen::Map<const ChainParams<7>>(&L.P_hat[70 * (L.n - 1)]);
  BaseParameters<7>::BaseVec bt, be, b0;
  bp.to_base(truth.parameters(), bt);
  bp.to_base(est, be);
  bp.to_base(nominal.parameters(), b0);
  int within10 = 0, large = 0, large_ok = 0;
  for (int i = 0; i < bt.size(); ++i) {
    const double rel = std::abs(be[i] - bt[i]) / std::abs(bt[i]);
    within10 += rel <= 0.1;
    if (std::abs(bt[i]) >= 0.02) {
      ++large;
      large_ok += rel <= 0.02;
    }
  }
  const double shrink = (b0 - bt).norm() / (be - bt).norm();
  std::printf("  panda_identify (composite law, 60 s): max e from 1 s %.3f mm; base parameters %d, within 10 %% %d; "
              "|b| >= 0.02 within 2 %%: %d of %d; |b_nominal - b| / |b_hat - b| = %.1f; nearest joint limit %.3f rad; "
              "largest |qd_i| / velocity limit %.2f\n",
              emax * 1e3, int(bt.size()), within10, large_ok, large, shrink, margin, speed);
  for (int i = 0; i < bt.size(); ++i)
    std::printf("    base %2d: truth %+.5e  estimate %+.5e  nominal %+.5e  error %.1f %%\n", i, bt[i], be[i], b0[i],
                100.0 * std::abs(be[i] - bt[i]) / std::abs(bt[i]));
  CHECK_EQ_INT(bt.size(), 43);
  CHECK_EQ_INT(large_ok, large);
  CHECK_EQ_INT(within10, 43);
  CHECK_LE(10.0, shrink);
}

void closed_loops() {
  compare_closed_loop(panda_payload_scenario(), 10.0, "panda_payload");
  compare_closed_loop(ur5_pose_scenario(), 10.0, "ur5_pose");
  compare_closed_loop(panda_identify_scenario(), 2.0, "panda_identify");
  identify_outcome();
}

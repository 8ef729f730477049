// tests/cpp/test_task_scenarios.cpp: closed-loop outcomes of the task scenarios on
// rac's chain plant (RK4 on ABA, friction, payload event), with the claim's bounds:
//  panda_payload: |e_p| < 1 mm from 1 s to 10 s except the 0.5 s after the payload
//    event, back below 1 mm within 0.5 s of it, |tau_i| <= effort_i, chattering
//    (mean |dtau| per sample) <= 0.05 N m; with the exact nominal arm the payload
//    mass estimate at 9 s within 5 % of 2 kg (with the stated 20 % arm error the
//    payload estimate absorbs the arm's error: printed, not asserted).
//  ur5_pose: |e_p| < 1 mm and |e_o| < 0.1 deg from 1 s on; the same torque and
//    chattering rules.
// The second run of a simulation allocates nothing. The payload regressor's
// excitation along the circle is printed (condition number of sum W^T W).
#include <cmath>
#include <cstdio>

#include <Eigen/Eigenvalues>

#include "rac/task/scenarios.hpp"

#include "alloc_count.hpp"  // after Eigen (its malloc declarations)
#include "check.hpp"

using namespace rac;

namespace {

template <int N, template <class> class TaskT>
void excitation(const ChainTaskSimulation<N, TaskT>& sim, const char* name) {
  const ChainTaskLog& L = sim.log();
  ChainModel<N> model(sim.truth(), Unknown::payload);
  Eigen::Matrix<double, 10, 10> G = Eigen::Matrix<double, 10, 10>::Zero();
  typename ChainModel<N>::Regressor W(N, 10);
  for (std::size_t k = 1000; k + 1 < L.n; k += 10) {
    JointVec<N> q, qd, qdd;
    for (int i = 0; i < N; ++i) {
      q[i] = L.q[N * k + i];
      qd[i] = L.qd[N * k + i];
      qdd[i] = (L.qd[N * (k + 1) + i] - L.qd[N * (k - 1) + i]) / (2 * L.dt);
    }
    model.update(q, qd);
    JointVec<N> tn;
    model.dynamics(qd, qdd, tn, &W);
    G += W.transpose() * W;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 10, 10>> es(G);
  const auto ev = es.eigenvalues();
  std::printf("%s: payload regressor excitation along the path: eigenvalues of sum W^T W from %.3g to %.3g "
              "(condition number %.3g); weakest direction [m, mc, I] = ",
              name, ev[0], ev[9], ev[9] / std::max(ev[0], 1e-300));
  for (int i = 0; i < 10; ++i) std::printf("%.2f ", es.eigenvectors()(i, 0));
  std::printf("\n");
  CHECK(ev[9] > 0.0);
}

void test_panda() {
  const PandaPayloadScenario sc = panda_payload_scenario();
  ChainTaskSimulation<7, Position3> sim(sc);
  sim.run();
  rac_alloc_count::start();
  const ChainTaskLog& L = sim.run();
  const long allocs = rac_alloc_count::stop();
  const TaskMetrics m = task_metrics(L, effort_or_default(sim.truth()), 1.0, sc.payload_time, 0.5, 1.0);
  const std::size_t k9 = 9000;
  std::printf("panda_payload: max |e| %.3f mm (1-10 s, outside the 0.5 s after the event), %.3f mm in it, "
              "recovery %.3f s, max |tau|/effort %.3f, chattering %.4f N m/sample, RMS %.3f mm, m_hat(9 s) %.3f kg "
              "(nominal arm x0.8: absorbs the arm's error), allocations %ld\n",
              m.max_e_mm, m.max_e_after_event_mm, m.recovery_s, m.torque_ratio, m.chattering, m.rms_e_mm,
              L.P_hat[10 * k9], allocs);
  CHECK(!L.diverged);
  CHECK(L.n == sc.steps() + 1);
  CHECK_MSG(m.max_e_mm < 1.0, "max e %g mm%g%g", m.max_e_mm, 0.0, 0.0);
  CHECK_MSG(m.recovery_s <= 0.5, "recovery %g s%g%g", m.recovery_s, 0.0, 0.0);
  CHECK(m.torque_ratio <= 1.0 + 1e-12);
  CHECK_MSG(m.chattering <= 0.05, "chattering %g%g%g", m.chattering, 0.0, 0.0);
  CHECK(allocs == 0 || allocs == -1);
  excitation(sim, "panda_payload");

  PandaPayloadScenario exact = sc;
  exact.nominal_scale = 1.0;
  ChainTaskSimulation<7, Position3> sim1(exact);
  const ChainTaskLog& L1 = sim1.run();
  const TaskMetrics m1 = task_metrics(L1, effort_or_default(sim1.truth()), 1.0, sc.payload_time, 0.5, 1.0);
  const double mh = L1.P_hat[10 * k9];
  std::printf("panda_payload, exact nominal arm: max |e| %.3f mm, recovery %.3f s, m_hat(9 s) %.4f kg (truth 2), "
              "c_hat = (%.3f, %.3f, %.3f) m (truth (0, 0, 0.05))\n",
              m1.max_e_mm, m1.recovery_s, mh, L1.P_hat[10 * k9 + 1] / mh, L1.P_hat[10 * k9 + 2] / mh,
              L1.P_hat[10 * k9 + 3] / mh);
  CHECK_MSG(std::abs(mh - 2.0) <= 0.1, "m_hat(9 s) %g kg%g%g", mh, 0.0, 0.0);
  CHECK(m1.max_e_mm < 1.0);
}

void test_ur5() {
  const Ur5PoseScenario sc = ur5_pose_scenario();
  ChainTaskSimulation<6, Pose6> sim(sc);
  const ChainTaskLog& L = sim.run();
  const TaskMetrics m = task_metrics(L, effort_or_default(sim.truth()), 1.0, -1.0, 0.5, 1.0);
  std::printf("ur5_pose: max |e_p| %.3f mm, max |e_o| %.4f deg (1-10 s), max |tau|/effort %.3f, chattering %.4f "
              "N m/sample, m_hat(9 s) %.3f kg (truth 1.5; nominal arm x0.8)\n",
              m.max_e_mm, m.max_e_deg, m.torque_ratio, m.chattering, L.P_hat[10 * 9000]);
  CHECK(!L.diverged);
  CHECK_MSG(m.max_e_mm < 1.0, "max e %g mm%g%g", m.max_e_mm, 0.0, 0.0);
  CHECK_MSG(m.max_e_deg < 0.1, "max e_o %g deg%g%g", m.max_e_deg, 0.0, 0.0);
  CHECK(m.torque_ratio <= 1.0 + 1e-12);
  CHECK_MSG(m.chattering <= 0.05, "chattering %g%g%g", m.chattering, 0.0, 0.0);
}

}  // namespace

int main() {
  test_panda();
  test_ur5();
  return rac_test::finish("test_task_scenarios");
}

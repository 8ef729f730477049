// tests/cpp/test_task_scenarios.cpp: closed-loop outcomes of the task scenarios on
// rac's chain plant (RK4 on ABA, friction, payload event), with the claim's bounds:
//  panda_payload: |e_p| < 1 mm from 1 s to 10 s except the 0.5 s after the payload
//    event, back below 1 mm within 0.5 s of it, |tau_i| <= effort_i, chattering
//    (mean |dtau| per sample) <= 0.05 N m; with the exact nominal arm the control
//    law's payload estimate at 9 s within 5 % of 2 kg (with the stated 20 % arm error
//    it absorbs the arm's error: printed, not asserted).
//  the load identifier (rac/adaptation/load_identifier.hpp) on panda_payload, with the
//    stated 20 % arm error: one load event, within 50 ms of the attachment; the payload
//    mass within 5 % and its centre of mass within 1 cm by 9 s; nothing reported
//    before the event. On cases the scenario does not name: no payload (no event, zero
//    payload), another payload (0.8 kg, CoM (3, -2, 8) cm, attached at 5.5 s, judged
//    4 s later), a load released again (a second event, the estimate back near 0),
//    an exciting null-space motion, and another nominal error (x 1.15); 3.6 kg (1.2 x
//    the rated 3 kg) flagged by prior_exceeded_time, the rated 3 kg not; ur5_pose's
//    tool (there from the start) weighed within 5 % by 9 s.
//  ur5_pose: |e_p| < 1 mm and |e_o| < 0.1 deg from 1 s on; the same torque and
//    chattering rules.
// The second run of a simulation allocates nothing. The payload regressor's
// excitation along the circle is printed (condition number of sum W^T W).
// The plant's step (one RK4 step per period): the 10 s joint trajectories of both
// scenarios within 2e-5 rad of the same runs at 8 substeps; friction_stiffness equal
// to the eigenvalues of M^-1 D computed another way; the substep guard keeps
// h lambda <= 2.5 (friction x 3 on the Panda: raised).
// The joint observer (rac/chain/joint_observer.hpp, rac/sensor.hpp observer_gain): its
// gain gives a stable error dynamics; the noise figure it is sized by equals a Monte
// Carlo run of the noise recursion to 3 %; the derived intensity is the largest that
// keeps the torque step; on the Panda with its model exact and three samples of delay
// the estimate at t_k is the true state to 1e-6 rad and 1e-4 rad/s on a smooth motion
// (the delayed sample is 10x further off); the closed loops with the joint sensor (noise 1e-5 rad,
// 1e-3 rad/s, encoder 2 pi / 2^20, one sample of delay) meet the claim, chattering
// <= 0.05 N m/sample included, and their second run allocates nothing.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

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


double com_error(const Params10& est, const Params10& truth) {
  if (est[0] <= 1e-9) return INFINITY;
  return (est.segment<3>(1) / est[0] - truth.segment<3>(1) / truth[0]).norm();
}
Params10 payload_at(const ChainTaskLog& L, double t) {
  const std::size_t k = std::min<std::size_t>(L.n - 1, static_cast<std::size_t>(std::llround(t / L.dt)));
  Params10 p;
  for (int i = 0; i < 10; ++i) p[i] = L.payload_id[10 * k + i];
  return p;
}

void identify_case(const char* what, PandaPayloadScenario sc, double t_judge, int events_expected) {
  ChainTaskSimulation<7, Position3> sim(sc);
  const ChainTaskLog& L = sim.run();
  CHECK(!L.diverged);
  const Params10 est = payload_at(L, t_judge);
  const Params10 before = payload_at(L, sc.payload_time - 0.05);
  const double mt = sc.payload_enabled ? sc.payload[0] : 0.0;
  std::printf("load identifier, %s: %zu load event(s)", what, L.load_events.size());
  for (double te : L.load_events) std::printf(" at %.3f s", te);
  std::printf("; payload at %.1f s: m %.4f kg (truth %.3f)", t_judge, est[0], mt);
  if (mt > 0.0)
    std::printf(", c (%.4f, %.4f, %.4f) m, %.2f mm from the truth", est[1] / est[0], est[2] / est[0], est[3] / est[0],
                1e3 * com_error(est, sc.payload));
  std::printf("; before the event m %.4f kg\n", before[0]);
  CHECK_MSG(static_cast<int>(L.load_events.size()) == events_expected, "%g events (expected %g)%g",
            static_cast<double>(L.load_events.size()), static_cast<double>(events_expected), 0.0);
  CHECK(before.cwiseAbs().maxCoeff() == 0.0);
  if (sc.payload_enabled && events_expected >= 1) {
    CHECK_MSG(L.load_events[0] >= sc.payload_time && L.load_events[0] <= sc.payload_time + 0.05, "event at %g s%g%g",
              L.load_events[0], 0.0, 0.0);
  }
  if (events_expected == 1 && sc.payload_enabled) {
    CHECK_MSG(std::abs(est[0] - mt) <= 0.05 * mt, "mass %g kg (truth %g)%g", est[0], mt, 0.0);
    CHECK_MSG(com_error(est, sc.payload) <= 0.01, "CoM error %g m%g%g", com_error(est, sc.payload), 0.0, 0.0);
  }
  if (events_expected == 0) CHECK(est.cwiseAbs().maxCoeff() == 0.0);
}

void test_load_identifier() {
  const PandaPayloadScenario sc = panda_payload_scenario();
  CHECK(sc.identify);
  identify_case("panda_payload", sc, 9.0, 1);
  PandaPayloadScenario none = sc;
  none.payload_enabled = false;
  identify_case("no payload", none, 9.0, 0);
  PandaPayloadScenario other = sc;
  other.payload = box_payload(0.8, Eigen::Vector3d(0.03, -0.02, 0.08), Eigen::Vector3d(0.1, 0.04, 0.06));
  other.payload_time = 5.5;
  identify_case("0.8 kg at 5.5 s", other, 10.0, 1);
  PandaPayloadScenario excited = sc;
  excited.controller.posture_amplitude << 0, 0, 0, 0, 0.3, 0.3, 0.3;
  excited.controller.posture_omega << 0, 0, 0, 0, 1.3, 1.7, 2.3;
  identify_case("with null-space excitation", excited, 9.0, 1);
  PandaPayloadScenario heavy = sc;
  heavy.nominal_scale = 1.15;
  identify_case("nominal arm x 1.15", heavy, 9.0, 1);
  // a nominal model whose error is not a per-link scale: masses +-20 % at random, centres
  // of mass moved by up to 1 cm, rotational inertias +-20 % (the identifier's arm model is
  // then only approximate): printed, and the mass judged against a looser 10 %
  {
    PandaPayloadScenario cad = sc;
    ChainDescription d = sc.arm;
    std::mt19937_64 g(11);
    std::uniform_real_distribution<double> U(-1.0, 1.0);
    for (auto& j : d.joints) {
      spatial::Inertia I = spatial::from_parameters(j.inertia);
      const double m = I.m * (1.0 + 0.2 * U(g));
      const Eigen::Vector3d c = I.h / I.m + 0.01 * Eigen::Vector3d(U(g), U(g), U(g));
      const Eigen::Matrix3d Sc = spatial::skew(I.h / I.m);
      const Eigen::Matrix3d Ic = (I.I - I.m * Sc.transpose() * Sc) * (1.0 + 0.2 * U(g));
      const Eigen::Matrix3d Sn = spatial::skew(c);
      spatial::Inertia J;
      J.m = m;
      J.h = m * c;
      J.I = Ic + m * Sn.transpose() * Sn;
      j.inertia = spatial::to_parameters(J);
    }
    cad.nominal_arm = d;
    ChainTaskSimulation<7, Position3> sim(cad);
    const ChainTaskLog& L = sim.run();
    const Params10 est = payload_at(L, 9.0);
    std::printf("load identifier, nominal with random per-parameter errors (not a scale): %zu event(s); payload at "
                "9 s m %.4f kg, CoM %.2f mm from the truth\n", L.load_events.size(), est[0],
                1e3 * com_error(est, sc.payload));
    CHECK(!L.diverged);
    CHECK(L.load_events.size() == 1);
    CHECK_MSG(std::abs(est[0] - 2.0) <= 0.2, "random nominal: mass %g%g%g", est[0], 0.0, 0.0);
  }

  // released again: the plant drops the payload at 7 s (a second event), the estimate returns
  PandaPayloadScenario drop = sc;
  drop.duration = 10.0;
  drop.payload_release_time = 7.0;
  ChainTaskSimulation<7, Position3> sim(drop);
  const ChainTaskLog& L = sim.run();
  const Params10 after = payload_at(L, 9.5);
  std::printf("load identifier, payload released at 7 s: %zu events", L.load_events.size());
  for (double te : L.load_events) std::printf(" at %.3f s", te);
  std::printf("; payload at 9.5 s m %.4f kg\n", after[0]);
  CHECK(L.load_events.size() == 2);
  if (L.load_events.size() == 2) CHECK(L.load_events[1] >= 7.0 && L.load_events[1] <= 7.05);
  CHECK_MSG(std::abs(after[0]) <= 0.1, "after release %g kg%g%g", after[0], 0.0, 0.0);

  CHECK(std::isnan(L.prior_exceeded_time));

  // beyond the rated payload: 1.2 x 3 kg is flagged (prior_exceeded_time), the rated 3 kg is not
  for (double m : {3.0, 3.6}) {
    PandaPayloadScenario big = sc;
    big.payload = box_payload(m, Eigen::Vector3d(0.0, 0.0, 0.05), Eigen::Vector3d(0.08, 0.08, 0.08));
    ChainTaskSimulation<7, Position3> s2(big);
    const ChainTaskLog& L2 = s2.run();
    std::printf("load identifier, %.1f kg (rated 3): prior exceeded at %.3f s\n", m, L2.prior_exceeded_time);
    if (m > 3.3) CHECK(L2.prior_exceeded_time >= big.payload_time && L2.prior_exceeded_time <= big.payload_time + 1.0);
    else CHECK(std::isnan(L2.prior_exceeded_time));
  }

  // ur5_pose weighs its tool from the start (no event): within 5 % by 9 s
  {
    const Ur5PoseScenario u = ur5_pose_scenario();
    CHECK(u.identify && !u.identifier.start_unloaded);
    ChainTaskSimulation<6, Pose6> s3(u);
    const ChainTaskLog& L3 = s3.run();
    const Params10 est = payload_at(L3, 9.0);
    std::printf("load identifier, ur5_pose: %zu events; tool at 9 s m %.4f kg (truth %.3f), CoM %.2f mm from the "
                "truth\n", L3.load_events.size(), est[0], u.payload[0], 1e3 * com_error(est, u.payload));
    CHECK(L3.load_events.empty());
    CHECK_MSG(std::abs(est[0] - u.payload[0]) <= 0.05 * u.payload[0], "ur5 tool %g kg%g%g", est[0], 0.0, 0.0);
    CHECK(std::isnan(L3.prior_exceeded_time));
  }
}

template <class Sc, int N, template <class> class TaskT>
void plant_step_case(Sc sc, const char* name) {
  sc.identify = false;
  sc.substeps = 1;
  ChainTaskSimulation<N, TaskT> one(sc);
  const std::vector<double> q1 = one.run().q;
  sc.substeps = 8;
  ChainTaskSimulation<N, TaskT> fine(sc);
  const ChainTaskLog& L8 = fine.run();
  CHECK(q1.size() == L8.q.size());
  double d = 0.0;
  for (std::size_t i = 0; i < q1.size() && i < L8.q.size(); ++i) d = std::max(d, std::abs(q1[i] - L8.q[i]));
  std::printf("%s: one RK4 step per period against 8 substeps: max |dq| %.3g rad over %zu samples\n", name, d,
              L8.n);
  CHECK_MSG(d <= 2e-5, "max |dq| %g rad against 8 substeps%g%g", d, 0.0, 0.0);
  CHECK(one.scenario().substeps == 1);  // h lambda < 2.5 at q0 on both arms
}

void test_plant_step() {
  plant_step_case<PandaPayloadScenario, 7, Position3>(panda_payload_scenario(), "panda_payload");
  plant_step_case<Ur5PoseScenario, 6, Pose6>(ur5_pose_scenario(), "ur5_pose");
  // friction_stiffness against the eigenvalues of M^-1 D (non-symmetric solver).
  PandaPayloadScenario sc = panda_payload_scenario();
  const SerialChain<7> arm(sc.arm);
  ChainData<7> d;
  JointMat<7> M;
  crba(arm, d, sc.q0, M);
  const JointVec<7> D = arm.damping() + sc.friction.viscous + sc.friction.coulomb / sc.friction.eps;
  const Eigen::EigenSolver<JointMat<7>> es(JointMat<7>(M.inverse() * D.asDiagonal()));
  const double lam = es.eigenvalues().real().maxCoeff();
  const double got = friction_stiffness(arm, sc.friction, sc.q0);
  CHECK_MSG(std::abs(got - lam) <= 1e-9 * lam, "friction_stiffness %g vs %g%g", got, lam, 0.0);
  // the guard's rule, then on the Panda with three times the friction
  CHECK(stable_substeps(1, 1e-3, 2000.0) == 1);
  CHECK(stable_substeps(1, 1e-3, 2600.0) == 2);
  CHECK(stable_substeps(3, 1e-3, 2600.0) == 3);
  CHECK(stable_substeps(1, 1e-3, 7300.0) == 4);
  sc.identify = false;
  sc.friction.viscous *= 3.0;
  sc.friction.coulomb *= 3.0;
  sc.duration = 2.0;
  ChainTaskSimulation<7, Position3> hard(sc);
  const int n = hard.scenario().substeps;
  const double h_lam = 1e-3 / n * friction_stiffness(arm, sc.friction, sc.q0);
  std::printf("panda_payload, friction x 3: %d substeps, h lambda %.2f\n", n, h_lam);
  CHECK(n >= 2);
  CHECK_MSG(h_lam <= 2.5, "h lambda %g%g%g", h_lam, 0.0, 0.0);
  CHECK(!hard.run().diverged);
}

}  // namespace

void test_observer_gain() {
  const double dt = 1e-3, sq = 1e-5, sv = 1e-3, alpha = 40.0;
  for (double w : {1e-4, 1e-2, 1.0, 1e2}) {
    const ObserverGain g = observer_gain(sq, sv, true, dt, w);
    Eigen::Matrix3d F;
    F << 1.0, dt, 0.5 * dt * dt, 0.0, 1.0, dt, 0.0, 0.0, 1.0;
    Eigen::Matrix3d KH = Eigen::Matrix3d::Zero();
    KH.leftCols<2>() = g.L;
    const Eigen::Matrix3d A = (Eigen::Matrix3d::Identity() - KH) * F;
    const double rho = A.eigenvalues().cwiseAbs().maxCoeff();
    CHECK_MSG(rho < 1.0, "observer spectral radius %g at w %g%g", rho, w, 0.0);
    // the noise recursion n_k = A n_{k-1} + L v_k, change of alpha q + qd per sample
    std::mt19937_64 gen(7);
    std::normal_distribution<double> nd;
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    double prev = 0.0, ss = 0.0;
    const int K = 400000, burn = 20000;
    for (int k = 0; k < K + burn; ++k) {
      const Eigen::Vector2d v(sq * nd(gen), sv * nd(gen));
      n = A * n + g.L * v;
      const double c = alpha * n[0] + n[1];
      if (k >= burn) ss += (c - prev) * (c - prev);
      prev = c;
    }
    const double mc = std::sqrt(ss / K);
    CHECK_MSG(std::abs(mc / g.step_noise(alpha, 1.0) - 1.0) < 0.03, "input step noise %g vs Monte Carlo %g at w %g",
              g.step_noise(alpha, 1.0), mc, w);
  }
  JointSensor s;
  s.q_noise_std = sq;
  s.qd_noise_std = sv;
  const double kq = alpha * 294.0, kv = 294.0, step = 0.02;
  const double w = derived_observer_intensity(s, dt, kq, kv, step);
  const ObserverGain at = observer_gain(sq, sv, true, dt, w), above = observer_gain(sq, sv, true, dt, 1.05 * w);
  std::printf("observer: derived intensity %.4g rad^2/s^5 (torque step %.4g N m; at 1.05 w %.4g)\n", w,
              at.step_noise(kq, kv), above.step_noise(kq, kv));
  CHECK(at.step_noise(kq, kv) <= step * (1.0 + 1e-9));
  CHECK(above.step_noise(kq, kv) > step);
  // a light joint: the cap (a quarter of the raw velocity's change per sample) binds
  const double wl = derived_observer_intensity(s, dt, kq, 0.5, step);
  const ObserverGain gl = observer_gain(sq, sv, true, dt, wl), gl2 = observer_gain(sq, sv, true, dt, 1.05 * wl);
  CHECK(std::sqrt(gl.step_cov(1, 1)) <= 0.25 * std::sqrt(2.0) * sv * (1.0 + 1e-9));
  CHECK(std::sqrt(gl2.step_cov(1, 1)) > 0.25 * std::sqrt(2.0) * sv || gl2.step_noise(kq, 0.5) > step);
  CHECK(wl > w);
}

void test_observer_prediction() {
  const PandaPayloadScenario sc = panda_payload_scenario();
  const SerialChain<7> arm(sc.arm);
  ChainPlantConfig pc;
  pc.friction = false;  // the observer's model is the arm exactly
  ChainPlant<7> plant(arm, pc);
  ChainData<7> d(arm);
  plant.reset(sc.q0, JointVec<7>::Zero(), 0.0);
  const int D = 3;
  const ObserverGain g = observer_gain(1e-6, 1e-4, true, 1e-3, 1.0);
  JointObserver<7> obs(arm, 1e-3, D);
  for (int i = 0; i < 7; ++i) obs.set_gain(i, g.L);
  obs.reset();
  std::vector<JointVec<7>> qs, qds;
  double worst_q = 0.0, worst_qd = 0.0, delayed_qd = 0.0;
  for (int k = 0; k <= 1000; ++k) {
    qs.push_back(plant.q());
    qds.push_back(plant.qd());
    const std::size_t r = static_cast<std::size_t>(std::max(0, k - D));
    JointVec<7> q = qs[r], qd = qds[r];
    obs.update(q, qd);
    if (k >= 100) {
      worst_q = std::max(worst_q, (q - plant.q()).cwiseAbs().maxCoeff());
      worst_qd = std::max(worst_qd, (qd - plant.qd()).cwiseAbs().maxCoeff());
      delayed_qd = std::max(delayed_qd, (qds[r] - plant.qd()).cwiseAbs().maxCoeff());
    }
    JointVec<7> a;  // a smooth motion: the torque of qdd = 0.5 sin(3 t + i) rad/s^2
    for (int i = 0; i < 7; ++i) a[i] = 0.5 * std::sin(3.0 * k * 1e-3 + i);
    const JointVec<7> tau = rnea(arm, d, plant.q(), plant.qd(), a);
    obs.applied(tau);
    plant.step(tau);
  }
  std::printf("observer on the exact Panda, %d samples of delay: max |q_hat - q| %.3g rad, |qd_hat - qd| %.3g rad/s "
              "(the delayed sample: %.3g rad/s)\n", D, worst_q, worst_qd, delayed_qd);
  CHECK_MSG(worst_q < 1e-6, "observer q error %g%g%g", worst_q, 0.0, 0.0);
  CHECK_MSG(worst_qd < 1e-4, "observer qd error %g%g%g", worst_qd, 0.0, 0.0);
  CHECK(delayed_qd > 10.0 * worst_qd);
}

template <int N, template <class> class TaskT>
void observer_loop(ChainTaskScenario<N, TaskT> sc, const char* name, bool pose) {
  sc.sensor.q_noise_std = 1e-5;
  sc.sensor.qd_noise_std = 1e-3;
  sc.sensor.encoder_resolution = 2.0 * M_PI / 1048576.0;
  sc.sensor.delay_samples = 1;
  ChainTaskSimulation<N, TaskT> sim(sc);
  sim.run();
  rac_alloc_count::start();
  const ChainTaskLog& L = sim.run();
  const long allocs = rac_alloc_count::stop();
  const double te = sc.payload_enabled ? sc.payload_time : -1.0;
  const TaskMetrics m = task_metrics(L, effort_or_default(sim.truth()), 1.0, te, 0.5, 1.0);
  std::printf("%s, joint noise 1e-5 rad + 1e-3 rad/s, encoder 2 pi/2^20, 1 sample delay, observer (w from %.3g "
              "to %.3g): max |e_p| %.3f mm, |e_o| %.4f deg, chattering %.4f N m/sample, allocations %ld\n",
              name, sim.observer_intensities().minCoeff(), sim.observer_intensities().maxCoeff(), m.max_e_mm,
              m.max_e_deg, m.chattering, allocs);
  CHECK(sim.scenario().sensor.estimator == JointEstimator::observer);
  CHECK(!L.diverged);
  CHECK_MSG(m.max_e_mm < 1.0, "max e %g mm%g%g", m.max_e_mm, 0.0, 0.0);
  if (pose) CHECK_MSG(m.max_e_deg < 0.1, "max e_o %g deg%g%g", m.max_e_deg, 0.0, 0.0);
  CHECK_MSG(m.chattering <= 0.05, "chattering %g%g%g", m.chattering, 0.0, 0.0);
  CHECK(allocs == 0 || allocs == -1);
}

int main() {
  test_observer_gain();
  test_observer_prediction();
  observer_loop(panda_payload_scenario(), "panda_payload", false);
  observer_loop(ur5_pose_scenario(), "ur5_pose", true);
  test_plant_step();
  test_panda();
  test_ur5();
  test_load_identifier();
  return rac_test::finish("test_task_scenarios");
}

// tests/cpp/test_task_chain.cpp: the task-space controller on chains (Panda, UR5).
// Identities with stated tolerances: Jdot against central differences of J and
// against tip_bias_acceleration; the payload regressor W against two RNEA calls;
// the SO(3) error rate against differences of log(R_d R^T); X_ddot_p and qdd_p are
// the time derivatives of X_dot_p and qd_p (central differences along a trajectory,
// posture term included); the posture term does not move the task (J (I - J^+ J) = 0);
// zero allocations in step(); bad inputs name their field. Unknown::payload_and_link_scales:
// W P = rnea(scaled links + payload) - rnea(nominal), and the last link's scale column lies
// in the span of the payload columns (why a payload and the last link's error cannot be
// told apart). The consistent body of the controller stays physically consistent and the
// posture excitation stays out of the task. Closed-loop outcomes of panda_payload and
// ur5_pose (and the load identifier) are in test_task_scenarios.cpp.
#include <cmath>
#include <cstdio>
#include <random>

#include "rac/task/scenarios.hpp"

#include "alloc_count.hpp"  // after Eigen (its malloc declarations)
#include "check.hpp"

using namespace rac;

namespace {

template <int N>
JointVec<N> random_q(const SerialChain<N>& c, std::mt19937_64& g) {
  std::uniform_real_distribution<double> U(0.1, 0.9);
  JointVec<N> q;
  for (int i = 0; i < N; ++i) {
    const double lo = std::isfinite(c.lower()[i]) ? c.lower()[i] : -3.0, hi = std::isfinite(c.upper()[i]) ? c.upper()[i] : 3.0;
    q[i] = lo + U(g) * (hi - lo);
  }
  return q;
}

template <int N>
void test_jacobian_dot(const ChainDescription& d) {
  const SerialChain<N> c(d);
  ChainData<N> data;
  std::mt19937_64 g(3);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  double worst_fd = 0.0, worst_bias = 0.0;
  for (int k = 0; k < 50; ++k) {
    const JointVec<N> q = random_q(c, g);
    JointVec<N> qd;
    for (int i = 0; i < N; ++i) qd[i] = 2.0 * U(g);
    ChainJacobian<N> J1, J2, Jd;
    forward_kinematics(c, data, q);
    tip_jacobian_dot(c, data, qd, Jd);
    const double h = 1e-6;
    tip_jacobian(c, data, JointVec<N>(q + h * qd), J1);
    tip_jacobian(c, data, JointVec<N>(q - h * qd), J2);
    const ChainJacobian<N> fd = (J1 - J2) / (2 * h);
    worst_fd = std::max(worst_fd, (fd - Jd).cwiseAbs().maxCoeff() / (1.0 + Jd.cwiseAbs().maxCoeff()));
    const Vec6 b = tip_bias_acceleration(c, data, q, qd);
    worst_bias = std::max(worst_bias, (Jd * qd - b).cwiseAbs().maxCoeff() / (1.0 + b.cwiseAbs().maxCoeff()));
  }
  std::printf("%s: Jdot vs central differences %.2g, Jdot qd vs tip_bias_acceleration %.2g\n", d.name.c_str(),
              worst_fd, worst_bias);
  CHECK_MSG(worst_fd < 1e-7, "Jdot fd %g%g%g", worst_fd, 0.0, 0.0);
  CHECK_MSG(worst_bias < 1e-12, "Jdot qd %g%g%g", worst_bias, 0.0, 0.0);
}

template <int N>
void test_payload_regressor(const ChainDescription& d) {
  const SerialChain<N> c(d);
  ChainModel<N> model(c, Unknown::payload);
  ChainData<N> data;
  std::mt19937_64 g(4);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const Params10 pay = box_payload(1.7, Eigen::Vector3d(0.02, -0.03, 0.06), Eigen::Vector3d(0.05, 0.1, 0.07));
  const ChainParams<N> th1 = c.parameters_with_payload(pay);
  double worst = 0.0, worst_block = 0.0;
  for (int k = 0; k < 100; ++k) {
    const JointVec<N> q = random_q(c, g);
    JointVec<N> qd, v, a;
    for (int i = 0; i < N; ++i) qd[i] = 2 * U(g), v[i] = 2 * U(g), a[i] = 3 * U(g);
    model.update(q, qd);
    JointVec<N> tau_nom;
    typename ChainModel<N>::Regressor W(N, 10);
    model.dynamics(v, a, tau_nom, &W);
    const JointVec<N> t0 = rnea_slotine_li(c, data, q, qd, v, a);
    const JointVec<N> t1 = rnea_slotine_li(c, data, th1, q, qd, v, a);
    const double s = 1.0 + t1.cwiseAbs().maxCoeff();
    worst = std::max(worst, ((t1 - t0) - W * pay).cwiseAbs().maxCoeff() / s);
    worst = std::max(worst, (tau_nom - t0).cwiseAbs().maxCoeff() / s);
    ChainRegressor<N> Y;
    regressor_slotine_li(c, data, q, qd, v, a, Y);
    Eigen::Matrix<double, N, 10> B;
    rnea_slotine_li(c, data, q, qd, v, a);
    forward_kinematics(c, data, q);  // regressor_block reads data.oMi
    task_detail::regressor_block(c, data, N - 1, B);
    worst_block = std::max(worst_block, (B - Y.template rightCols<10>()).cwiseAbs().maxCoeff() / (1.0 + Y.cwiseAbs().maxCoeff()));
  }
  std::printf("%s: W payload = rnea difference to %.2g, last block = regressor_slotine_li's to %.2g\n",
              d.name.c_str(), worst, worst_block);
  CHECK_MSG(worst < 1e-12, "payload regressor %g%g%g", worst, 0.0, 0.0);
  CHECK_MSG(worst_block < 1e-13, "block %g%g%g", worst_block, 0.0, 0.0);
}

void test_so3() {
  std::mt19937_64 g(5);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  double worst_log = 0.0, worst_rate = 0.0, worst_id = 0.0;
  for (int k = 0; k < 300; ++k) {
    Eigen::Vector3d phi(U(g), U(g), U(g));
    phi *= (k < 100 ? 1e-5 : (k < 200 ? 1.0 : 3.1)) / phi.norm() * std::abs(U(g));
    worst_log = std::max(worst_log, (so3::log(so3::exp(phi)) - phi).norm());
    // phi_dot vs central differences along R_d(t) = exp(w_d t) Rd0, R(t) = exp(w t) R0.
    const Eigen::Vector3d wd(U(g), U(g), U(g)), w(U(g), U(g), U(g));
    const Eigen::Matrix3d R0 = so3::exp(Eigen::Vector3d(U(g), U(g), U(g)));
    const Eigen::Matrix3d Rd0 = so3::exp(phi) * R0;  // R_d R^T = exp(phi) at t = 0
    if (phi.norm() > 3.0) continue;                 // the rate is singular at pi
    const so3::OrientationError oe = so3::orientation_error(Rd0, wd, R0, w);
    const double h = 1e-6;
    auto err = [&](double t) { return so3::log(so3::exp(wd * t) * Rd0 * (so3::exp(w * t) * R0).transpose()); };
    const Eigen::Vector3d fd = (err(h) - err(-h)) / (2 * h);
    worst_rate = std::max(worst_rate, (fd - oe.phi_dot).norm());
    // phi^T phi_dot = phi^T (omega_d - omega) (the identity the proof needs).
    worst_id = std::max(worst_id, std::abs(oe.phi.dot(oe.phi_dot) - oe.phi.dot(wd - w)));
  }
  std::printf("so3: log(exp) %.2g, phi_dot vs differences %.2g, phi' phi_dot identity %.2g\n", worst_log, worst_rate,
              worst_id);
  CHECK(worst_log < 1e-9);
  CHECK(worst_rate < 1e-6);
  CHECK(worst_id < 1e-12);
}

// X_ddot_p and qdd_p are the time derivatives of X_dot_p and qd_p along any motion.
template <int N, template <class> class TaskT>
void test_derivatives(const ChainDescription& d, const TaskPath& path, const JointVec<N>& qc, double posture_gain) {
  using Ctrl = TaskController<ChainModel<N>, TaskT>;
  typename Ctrl::Config cfg(10);
  cfg.law = Law::computed_torque;
  cfg.alpha = 7.0;
  cfg.singular_threshold = 1e-9;
  cfg.posture_gain = posture_gain;
  cfg.q_posture = qc + JointVec<N>::Constant(0.1);
  const SerialChain<N> c(d);
  Ctrl ctrl(ChainModel<N>(c, Unknown::payload), cfg);
  auto motion = [&](double t, typename Ctrl::Measurement& m) {
    for (int i = 0; i < N; ++i) {
      m.q[i] = qc[i] + 0.2 * std::sin(1.3 * t + i);
      m.qd[i] = 0.2 * 1.3 * std::cos(1.3 * t + i);
    }
  };
  double wq = 0.0, wx = 0.0, wn = 0.0;
  for (int k = 0; k < 20; ++k) {
    const double t = 0.37 * k, h = 1e-5;
    typename Ctrl::Measurement m;
    motion(t + h, m);
    const auto qp1 = ctrl.step(m, path(t + h)).q_dot_p;
    const auto Z1 = ctrl.output().Z_x + ctrl.output().e_dot * 0.0;
    (void)Z1;
    motion(t - h, m);
    const auto qp0 = ctrl.step(m, path(t - h)).q_dot_p;
    motion(t, m);
    const auto& o = ctrl.step(m, path(t));
    CHECK(!(o.status & status::kSingular));
    const auto fd = ((qp1 - qp0) / (2 * h)).eval();
    wq = std::max(wq, (fd - o.q_ddot_p).cwiseAbs().maxCoeff() / (1.0 + o.q_ddot_p.cwiseAbs().maxCoeff()));
    // Null space: J (qd_p - J^+ X_dot_p) = 0, i.e. J qd_p = X_dot_p.
    ChainModel<N>& md = ctrl.model();
    md.update(m.q, m.qd);
    TaskTerms<TaskT<ChainModel<N>>::M, N> tt;
    TaskT<ChainModel<N>>().evaluate(md, m, path(t), cfg.alpha, tt);
    wn = std::max(wn, (tt.J * o.q_dot_p - tt.X_dot_p).cwiseAbs().maxCoeff());
    // X_ddot_p vs differences of X_dot_p.
    TaskTerms<TaskT<ChainModel<N>>::M, N> t1, t0;
    typename Ctrl::Measurement m1, m0;
    motion(t + h, m1);
    motion(t - h, m0);
    md.update(m1.q, m1.qd);
    TaskT<ChainModel<N>>().evaluate(md, m1, path(t + h), cfg.alpha, t1);
    md.update(m0.q, m0.qd);
    TaskT<ChainModel<N>>().evaluate(md, m0, path(t - h), cfg.alpha, t0);
    wx = std::max(wx, ((t1.X_dot_p - t0.X_dot_p) / (2 * h) - tt.X_ddot_p).cwiseAbs().maxCoeff() /
                          (1.0 + tt.X_ddot_p.cwiseAbs().maxCoeff()));
  }
  std::printf("%s %s k0=%g: qdd_p vs d/dt qd_p %.2g, X_ddot_p vs d/dt X_dot_p %.2g, |J qd_p - X_dot_p| %.2g\n",
              d.name.c_str(), TaskT<ChainModel<N>>::name, posture_gain, wq, wx, wn);
  CHECK_MSG(wq < 1e-6, "qdd_p %g%g%g", wq, 0.0, 0.0);
  CHECK_MSG(wx < 1e-6, "Xdd_p %g%g%g", wx, 0.0, 0.0);
  CHECK_MSG(wn < 1e-10, "null space %g%g%g", wn, 0.0, 0.0);
}


template <int N>
void test_scales_regressor(const ChainDescription& d) {
  const SerialChain<N> c(d);
  const SerialChain<N> nominal = c.scaled(0.8);
  ChainModel<N> model(nominal, Unknown::payload_and_link_scales);
  CHECK(model.num_parameters() == 10 + N - 1);
  ChainData<N> data;
  std::mt19937_64 g(5);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  // a truth: every link but the last scaled by 1 + d_i, a payload (with the last link's own error in it)
  Eigen::Matrix<double, N - 1, 1> dsc;
  for (int i = 0; i < N - 1; ++i) dsc[i] = 0.3 * U(g);
  const Params10 pay = box_payload(1.3, Eigen::Vector3d(-0.01, 0.04, 0.03), Eigen::Vector3d(0.05, 0.08, 0.1));
  ChainParams<N> th = nominal.parameters();
  for (int i = 0; i < N - 1; ++i) th.template segment<10>(10 * i) *= 1.0 + dsc[i];
  th.template segment<10>(10 * (N - 1)) += nominal.payload_in_last_frame(pay);
  typename ChainModel<N>::ParamVector P(10 + N - 1);
  P << pay, dsc;
  double worst = 0.0, worst_rank = 0.0;
  for (int k = 0; k < 50; ++k) {
    const JointVec<N> q = random_q(c, g);
    JointVec<N> qd, v, a;
    for (int i = 0; i < N; ++i) qd[i] = 2 * U(g), v[i] = 2 * U(g), a[i] = 3 * U(g);
    model.update(q, qd);
    JointVec<N> tau_nom;
    typename ChainModel<N>::Regressor W(N, 10 + N - 1);
    model.dynamics(v, a, tau_nom, &W);
    const JointVec<N> t0 = rnea_slotine_li(nominal, data, q, qd, v, a);
    const JointVec<N> t1 = rnea_slotine_li(nominal, data, th, q, qd, v, a);
    const double s = 1.0 + t1.cwiseAbs().maxCoeff();
    worst = std::max(worst, ((t1 - t0) - W * P).cwiseAbs().maxCoeff() / s);
    worst = std::max(worst, (tau_nom - t0).cwiseAbs().maxCoeff() / s);
    // the last link's scale column Y_N theta_k,N = (Y_N T) (T^-1 theta_k,N): in the payload columns' span
    ChainRegressor<N> Y;
    regressor_slotine_li(nominal, data, q, qd, v, a, Y);
    const JointVec<N> col = Y.template rightCols<10>() * nominal.parameters().template tail<10>();
    const JointVec<N> via = W.leftCols(10) * model.tip_body_nominal();
    worst_rank = std::max(worst_rank, (col - via).cwiseAbs().maxCoeff() / (1.0 + col.cwiseAbs().maxCoeff()));
  }
  std::printf("%s: payload_and_link_scales W P = rnea difference to %.2g; last link's scale column = payload "
              "columns x T^-1 theta_k,N to %.2g\n", d.name.c_str(), worst, worst_rank);
  CHECK_MSG(worst < 1e-12, "scales regressor %g%g%g", worst, 0.0, 0.0);
  CHECK_MSG(worst_rank < 1e-12, "collinearity %g%g%g", worst_rank, 0.0, 0.0);
}

// The controller's consistent body (natural gradient and projection) stays a physical body
// along a closed-loop run; with projection the tracking claim holds (the natural gradient
// from a light start body is slow to take the payload up: printed, bounded); the posture
// excitation turns the wrist without disturbing the task.
void test_consistent_body_and_excitation() {
  for (int mode = 0; mode < 2; ++mode) {
    PandaPayloadScenario sc = panda_payload_scenario();
    sc.duration = 6.0;
    auto& c = sc.controller;
    ChainModel<7> cm(SerialChain<7>(sc.arm).scaled(sc.nominal_scale), Unknown::payload);
    c.consistent_block = 0;
    c.consistent_mode = mode == 0 ? adaptation::ConsistentMode::bregman : adaptation::ConsistentMode::projected;
    c.consistent_gain = 10.0;
    // the payload block is a body of its own here (prior from the rated payload, not the truth)
    c.consistent_offset = adaptation::pseudo_inertia_ball(0.05, Eigen::Vector3d::Zero(), 0.05);
    c.consistent_prior.mass_lo = 0.0;
    c.consistent_prior.mass_hi = 3.05;
    c.consistent_prior.com_lo.setConstant(-0.15);
    c.consistent_prior.com_hi.setConstant(0.15);
    ChainTaskSimulation<7, Position3> sim(sc);
    const ChainTaskLog& L = sim.run();
    double min_eig = 1e300;
    for (std::size_t k = 0; k < L.n; k += 10) {
      Params10 b = c.consistent_offset;
      for (int i = 0; i < 10; ++i) b[i] += L.P_hat[10 * k + i];
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(adaptation::pseudo_inertia(b), Eigen::EigenvaluesOnly);
      min_eig = std::min(min_eig, es.eigenvalues()[0] / std::max(b[0], 1e-12));
    }
    const TaskMetrics m = task_metrics(L, effort_or_default(sim.truth()), 1.0, sc.payload_time, 0.5, 1.0);
    std::printf("panda_payload with the consistent body (%s): min eig J / m %.3g over the run, max |e| %.3f mm, "
                "recovery %.3f s, chattering %.4f\n", mode == 0 ? "natural gradient" : "projection", min_eig,
                m.max_e_mm, m.recovery_s, m.chattering);
    CHECK(!L.diverged);
    CHECK_MSG(min_eig >= -1e-9, "pseudo-inertia %g%g%g", min_eig, 0.0, 0.0);
    if (mode == 1) {  // projection: the claim holds
      CHECK_MSG(m.max_e_mm < 1.0, "max e %g mm%g%g", m.max_e_mm, 0.0, 0.0);
      CHECK_MSG(m.recovery_s <= 0.5, "recovery %g%g%g", m.recovery_s, 0.0, 0.0);
    } else {
      // natural gradient from a light start body: its rate scales with the body (J S J), so it
      // picks the 2 kg up slowly (measured 1.77 mm after the event, recovery 1.5 s): bounded only
      CHECK_MSG(m.max_e_mm < 5.0, "max e %g mm%g%g", m.max_e_mm, 0.0, 0.0);
    }
  }
  {
    PandaPayloadScenario sc = panda_payload_scenario();
    sc.duration = 6.0;
    sc.controller.posture_amplitude << 0, 0, 0, 0, 0.3, 0.3, 0.3;
    sc.controller.posture_omega << 0, 0, 0, 0, 1.3, 1.7, 2.3;
    ChainTaskSimulation<7, Position3> sim(sc);
    const ChainTaskLog& L = sim.run();
    const TaskMetrics m = task_metrics(L, effort_or_default(sim.truth()), 1.0, sc.payload_time, 0.5, 1.0);
    double lo = 1e9, hi = -1e9;
    for (std::size_t k = 1000; k < L.n; ++k) lo = std::min(lo, L.q[7 * k + 6]), hi = std::max(hi, L.q[7 * k + 6]);
    std::printf("panda_payload with null-space excitation (0.3 rad on joints 5-7): joint 7 swings %.3f rad, "
                "max |e| %.3f mm, recovery %.3f s, chattering %.4f\n", hi - lo, m.max_e_mm, m.recovery_s,
                m.chattering);
    CHECK(!L.diverged);
    CHECK_MSG(hi - lo > 0.3, "joint 7 swing %g%g%g", hi - lo, 0.0, 0.0);
    CHECK_MSG(m.max_e_mm < 1.0, "max e %g mm%g%g", m.max_e_mm, 0.0, 0.0);
  }
  PandaPayloadScenario bad = panda_payload_scenario();
  bad.controller.consistent_block = 5;  // 5 + 10 > 10 parameters
  CHECK_THROWS_WITH((ChainTaskSimulation<7, Position3>(bad)), "TaskControllerConfig.consistent_block");
  bad = panda_payload_scenario();
  bad.controller.consistent_block = 0;  // offset 0 + P_hat0 0: no body to start the natural gradient from
  bad.controller.consistent_prior.mass_hi = 3.0;
  CHECK_THROWS_WITH((ChainTaskSimulation<7, Position3>(bad)), "TaskControllerConfig.consistent_offset");
  bad = panda_payload_scenario();
  bad.identifier.detect_factor = 0.5;
  CHECK_THROWS_WITH((ChainTaskSimulation<7, Position3>(bad)), "LoadIdentifierConfig.detect_factor");
}

void test_no_allocation_and_bad_input() {
  PandaPayloadScenario sc = panda_payload_scenario();
  const SerialChain<7> c(sc.arm);
  PandaPayloadScenario::Controller ctrl(ChainModel<7>(c.scaled(0.8), Unknown::payload), sc.controller);
  PandaPayloadScenario::Controller::Measurement m;
  m.q = sc.q0;
  m.qd.setConstant(0.1);
  const TaskReference r = sc.path(0.2);
  rac_alloc_count::start();
  double s = 0.0;
  for (int k = 0; k < 1000; ++k) s += ctrl.step(m, r).tau[0];
  const long n = rac_alloc_count::stop();
  std::printf("panda step: %ld allocations in 1000 steps\n", n);
  CHECK(std::isfinite(s));
  CHECK(n == 0 || n == -1);
  // NaN measurement: the fault bit and the safe torque g_k(q_last).
  m.qd[3] = NAN;
  const auto& o = ctrl.step(m, r);
  CHECK(status::is_fault(o.status));
  CHECK(o.tau.allFinite());

  PandaPayloadScenario bad = sc;
  bad.payload[4] = -1.0;  // negative I_xx: not a rigid body
  CHECK_THROWS_WITH((ChainTaskSimulation<7, Position3>(bad)), "ChainTaskScenario.payload");
  bad = sc;
  bad.controller.P_hat0 = Eigen::VectorXd::Zero(70);  // sized for all_links while the model adapts 10
  CHECK_THROWS_WITH((ChainTaskSimulation<7, Position3>(bad)), "TaskControllerConfig.P_hat0");
  bad = sc;
  bad.controller.alpha = NAN;
  CHECK_THROWS_WITH((ChainTaskSimulation<7, Position3>(bad)), "TaskControllerConfig.alpha");
  // A path out of reach: circle centred 2 m away.
  TaskPath far = sc.path;
  far.centre = Eigen::Vector3d(2.0, 0.0, 0.5);
  JointVec<7> seed = sc.q0;
  CHECK_THROWS_WITH(initial_configuration(c, far, Eigen::Vector3d::Zero(), seed, false, "panda_payload"),
                    "panda_payload.path");
  // Missing effort limits: the stated default.
  ChainDescription d = sc.arm;
  d.joints[6].effort = INFINITY;
  const SerialChain<7> c2(d);
  CHECK(effort_or_default(c2)[6] == kDefaultEffort);
  CHECK(effort_or_default(c2)[0] == 87.0);
}

}  // namespace

int main() {
  test_jacobian_dot<7>(robots::panda());
  test_jacobian_dot<6>(robots::ur5());
  test_payload_regressor<7>(robots::panda());
  test_payload_regressor<6>(robots::ur5());
  test_scales_regressor<7>(robots::panda());
  test_scales_regressor<6>(robots::ur5());
  test_so3();
  {
    const PandaPayloadScenario p = panda_payload_scenario();
    test_derivatives<7, Position3>(p.arm, p.path, p.q0, 0.0);
    test_derivatives<7, Position3>(p.arm, p.path, p.q0, 3.0);
    const Ur5PoseScenario u = ur5_pose_scenario();
    test_derivatives<6, Pose6>(u.arm, u.path, u.q0, 0.0);
  }
  test_no_allocation_and_bad_input();
  test_consistent_body_and_excitation();
  return rac_test::finish("test_task_chain");
}

// tests/cpp/test_task_two_link.cpp: the generic task-space controller on the paper's
// arm, TaskController<TwoLinkModel, PlanarPosition>, reproduces rac::Controller:
// (1) step by step on random valid inputs for every law (1e-12 relative), faults
// included; (2) over the closed loop of the `tuned` scenario with the gradient law (10 s at
// 1 kHz, RK4 plant), the joint trajectory and torque equal rac::simulate's log to 1e-12; (3)
// lyapunov() on demand equals the log's V; (4) zero allocations in step().
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "rac/rac.hpp"
#include "rac/task/two_link_controller.hpp"

#include "alloc_count.hpp"  // after Eigen (its malloc declarations)
#include "check.hpp"

using namespace rac;

namespace {

// The law the generic controller implements: the gradient estimator of eq. (36), no
// joint terms (rac::Controller's `tuned` now uses the composite estimator).
ControllerConfig gradient_only(ControllerConfig c) {
  c.estimator = Estimator::gradient;
  c.Gamma_joint.setZero();
  return c;
}
Scenario tuned_gradient() {
  Scenario sc = tuned_scenario();
  sc.controller = gradient_only(sc.controller);
  return sc;
}

ArmMeasurement<2> to_arm(const Measurement& m) {
  ArmMeasurement<2> a;
  a.q = m.q;
  a.qd = m.qd;
  a.has_position = true;
  a.position.head<2>() = m.X;
  return a;
}

void test_steps_all_laws() {
  std::mt19937_64 g(11);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const Law laws[] = {Law::proposed, Law::computed_torque, Law::adaptive, Law::robust, Law::pd_gravity};
  for (Law law : laws) {
    for (int variant = 0; variant < 2; ++variant) {
      ControllerConfig cfg = tuned_gradient().controller;
      cfg.law = law;
      if (variant == 1) {  // paper gains, discontinuous robust term, non-diagonal Gamma, nominal lengths
        cfg = gradient_only(paper_scenario().controller);
        cfg.law = law;
        cfg.Gamma(0, 1) = cfg.Gamma(1, 0) = 0.3;
        cfg.jacobian_lengths = Vec2(0.9, 0.95);
      }
      Controller ref(cfg);
      TwoLinkTaskController gen = make_two_link_task_controller(cfg);
      double worst = 0.0;
      for (int k = 0; k < 400; ++k) {
        Measurement m;
        // q2 in [0.01, 3.1]: both sides of the damped-inverse threshold.
        m.q = Vec2(3.0 * U(g), 0.01 + 3.1 * std::abs(U(g)));
        m.qd = Vec2(2 * U(g), 2 * U(g));
        m.X = forward_kinematics(1.0, 1.0, m.q) + Vec2(0.02 * U(g), 0.02 * U(g));
        Reference r;
        r.Xd = m.X + Vec2(0.05 * U(g), 0.05 * U(g));
        r.Xd_dot = Vec2(U(g), U(g));
        r.Xd_ddot = Vec2(U(g), U(g));
        if (k % 97 == 5) m.qd[1] = std::numeric_limits<double>::quiet_NaN();  // fault path
        if (k % 89 == 7) m.q[0] = 1e7;                                         // range fault
        const ControlOutput& a = ref.step(m, r);
        const auto& b = gen.step(to_arm(m), task_reference(r));
        CHECK_EQ_INT(a.status, b.status);
        const double scale = 1.0 + a.tau.cwiseAbs().maxCoeff();
        worst = std::max(worst, (a.tau - b.tau).cwiseAbs().maxCoeff() / scale);
        worst = std::max(worst, (ref.P_hat() - gen.P_hat()).cwiseAbs().maxCoeff() / (1.0 + ref.P_hat().norm()));
      }
      CHECK_MSG(worst <= 1e-12, "law %g variant %g: worst relative difference %g", double(int(law)), double(variant),
                worst);
    }
  }
}

// The closed loop: the plant, measured as Simulation measures it (no delay, no noise,
// no filter in `tuned`), stepped with the generic controller; compared with the log.
void test_tuned_closed_loop() {
  const Scenario sc = tuned_gradient();
  const SimulationLog log = simulate(sc);
  TwoLinkTaskController gen = make_two_link_task_controller(sc.controller);
  Plant p(sc.arm, sc.terms, sc.substeps);
  p.set_state(sc.initial);
  const double dt = sc.controller.dt;
  double dq = 0.0, dtau = 0.0, dV = 0.0, dP = 0.0;
  const Vec5 theta_k = theta(sc.controller.known);
  for (std::size_t k = 0; k <= sc.steps(); ++k) {
    const double t = static_cast<double>(k) * dt;
    ArmMeasurement<2> m;
    m.q = p.state().q;
    m.qd = p.state().qd;
    m.has_position = true;
    m.position.head<2>() = p.X();
    const Vec5 P_used = gen.P_hat();
    const auto& o = gen.step(m, task_reference(sc.path(t)));
    for (int i = 0; i < 2; ++i) {
      dq = std::max(dq, std::abs(m.q[i] - log.q[2 * k + i]));
      dtau = std::max(dtau, std::abs(o.tau[i] - log.tau[2 * k + i]));
    }
    for (int i = 0; i < 5; ++i) dP = std::max(dP, std::abs(P_used[i] - log.P_hat[5 * k + i]) / (1.0 + std::abs(P_used[i])));
    const Vec2 e = sc.path(t).Xd - p.X();
    const double V = gen.lyapunov(e, o.Z_q, mass_matrix(p.theta_true(), p.state_trig()),
                                  (p.theta_true() - theta_k) - P_used);
    dV = std::max(dV, std::abs(V - log.V[k]) / (1.0 + std::abs(log.V[k])));
    if (k == sc.steps()) break;
    p.step(o.tau, dt);
  }
  std::printf("tuned closed loop, generic vs rac::simulate: max |dq| %.3g rad, |dtau| %.3g N m, dP %.3g, dV %.3g\n",
              dq, dtau, dP, dV);
  CHECK(log.n == sc.steps() + 1);
  CHECK_MSG(dq <= 1e-12, "dq %g (tol %g)%g", dq, 1e-12, 0.0);
  CHECK_MSG(dtau <= 1e-12 * 35.0, "dtau %g (tol %g)%g", dtau, 35e-12, 0.0);
  CHECK_MSG(dP <= 1e-12, "dP %g%g%g", dP, 0.0, 0.0);
  CHECK_MSG(dV <= 1e-12, "dV %g%g%g", dV, 0.0, 0.0);
}

void test_no_allocation() {
  const Scenario sc = tuned_gradient();
  TwoLinkTaskController gen = make_two_link_task_controller(sc.controller);
  ArmMeasurement<2> m;
  m.q = sc.initial.q;
  m.qd = Vec2(0.1, -0.2);
  const TaskReference r = task_reference(sc.path(0.3));
  rac_alloc_count::start();
  double s = 0.0;
  for (int k = 0; k < 1000; ++k) s += gen.step(m, r).tau[0];
  const long n = rac_alloc_count::stop();
  CHECK(std::isfinite(s));
  CHECK(n == 0 || n == -1);
}

void test_bad_config() {
  ControllerConfig c = tuned_gradient().controller;
  c.regressor = RegressorForm::acceleration;
  CHECK_THROWS_WITH(make_two_link_task_controller(c), "ControllerConfig.regressor");
  CHECK_THROWS_WITH(make_two_link_task_controller(tuned_scenario().controller), "ControllerConfig.estimator");
  TwoLinkTaskController::Config t = two_link_task_config(tuned_gradient().controller);
  t.alpha = -1.0;
  CHECK_THROWS_WITH(TwoLinkTaskController(TwoLinkModel(), t), "TaskControllerConfig.alpha");
  t = two_link_task_config(tuned_gradient().controller);
  t.P_hat0 = Vec5::Constant(50.0);
  CHECK_THROWS_WITH(TwoLinkTaskController(TwoLinkModel(), t), "TaskControllerConfig.P_hat0");
}

}  // namespace

int main() {
  test_steps_all_laws();
  test_tuned_closed_loop();
  test_no_allocation();
  test_bad_config();
  return rac_test::finish("test_task_two_link");
}

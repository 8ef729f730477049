// tests/cpp/test_task_two_link.cpp: rac::Controller is the generic task-space
// controller TaskController<TwoLinkModel, PlanarPosition> behind the paper's interface;
// it reproduces the previous, separate implementation of rac::Controller (kept in
// tests/cpp/reference/two_link_controller_v0.hpp):
// (1) step by step on random valid inputs for every law and configuration (the
//     gradient and composite laws, joint terms, dead zone, leakage, forgetting, box,
//     torque limit with freeze, the printed acceleration regressor with and without its
//     filter, measured X_dot, V of eq. (28)), faults included: 1e-12 relative;
// (2) over the closed loops of the shipped scenarios (10 s at 1 kHz, RK4 plant, exact
//     measurement): the joint trajectory, torque and P_hat of rac::simulate equal the
//     previous controller's closed loop bitwise here (asserted to 1e-12), V too
//     (TaskController::lyapunov with the diagonal of the Cholesky inverse, as before)
//     (paper_literal, unstable by design, up to where rac::simulate stops it);
// (3) the generic controller alone (make_two_link_task_controller) equals rac::Controller;
// (4) zero allocations in step().
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "rac/rac.hpp"
#include "rac/task/two_link_controller.hpp"
#include "reference/two_link_controller_v0.hpp"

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

double rel(double a, double b) { return std::abs(a - b) / (1.0 + std::abs(a)); }
template <class A, class B>
double rel(const A& a, const B& b) {
  return (a - b).cwiseAbs().maxCoeff() / (1.0 + a.cwiseAbs().maxCoeff());
}

// Configurations the replay covers, each under every law.
std::vector<std::pair<const char*, ControllerConfig>> configurations() {
  std::vector<std::pair<const char*, ControllerConfig>> v;
  v.emplace_back("tuned (composite, joint terms, forgetting, box, limit + freeze)", tuned_scenario().controller);
  v.emplace_back("identify (viscous terms too)", identify_scenario().controller);
  v.emplace_back("tuned, gradient", tuned_gradient().controller);
  ControllerConfig c = gradient_only(paper_scenario().controller);  // paper gains, discontinuous u_r
  c.Gamma(0, 1) = c.Gamma(1, 0) = 0.3;
  c.jacobian_lengths = Vec2(0.9, 0.95);
  v.emplace_back("paper, non-diagonal Gamma, nominal lengths", c);
  v.emplace_back("paper_literal (acceleration regressor)", paper_literal_scenario().controller);
  c = paper_literal_scenario().controller;
  c.qdd_filter_time_constant = 0.02;
  v.emplace_back("paper_literal, qdd filter 20 ms", c);
  c = tuned_gradient().controller;
  c.dead_zone = 0.01;
  c.leakage = adaptation::Leakage::sigma;
  c.leakage_gain = 0.5;
  v.emplace_back("gradient, dead zone, sigma-modification", c);
  c = tuned_scenario().controller;
  c.leakage = adaptation::Leakage::e_modification;
  c.leakage_gain = 0.2;
  c.prediction_normalisation = 0.1;
  c.rho_mode = RhoMode::bound;
  c.xi_f0 = 1.0;
  c.xi_f1 = 2.0;
  c.xi_t = 0.5;
  v.emplace_back("composite, e-modification, normalised, rho bound", c);
  c = tuned_scenario().controller;
  c.fault_policy = FaultPolicy::hold;
  c.Gamma_joint.setZero();
  c.Gamma_joint[0] = c.Gamma_joint[1] = 2.0;  // b only: the fault's gravity includes it
  v.emplace_back("composite, bias terms only, hold policy", c);
  return v;
}

// (1) and (3): random inputs, a random-walk state so that the filters see a signal.
void test_steps_against_v0() {
  std::mt19937_64 g(11);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const Law laws[] = {Law::proposed, Law::computed_torque, Law::adaptive, Law::robust, Law::pd_gravity};
  int cases = 0;
  for (const auto& [name, base] : configurations()) {
    for (Law law : laws) {
      for (int xdot = 0; xdot < 2; ++xdot) {
        ControllerConfig cfg = base;
        cfg.law = law;
        rac_reference::ControllerV0 ref(cfg);
        Controller now(cfg);
        TwoLinkTaskController gen = make_two_link_task_controller(cfg);
        double worst = 0.0, worst_V = 0.0, worst_gen = 0.0;
        int faults = 0;
        Vec2 q(0.3, 1.2), qd(0.0, 0.0);
        for (int k = 0; k < 400; ++k) {
          // q2 in [0.01, 3.1] over the run: both sides of the damped-inverse threshold.
          q += Vec2(0.05 * U(g), 0.05 * U(g));
          q[1] = std::min(std::max(q[1], 0.01), 3.1);
          qd = 0.9 * qd + Vec2(0.3 * U(g), 0.3 * U(g));
          Measurement m;
          m.q = q;
          m.qd = qd;
          m.X = forward_kinematics(1.0, 1.0, m.q) + Vec2(0.02 * U(g), 0.02 * U(g));
          if (xdot) {
            m.has_X_dot = true;
            m.X_dot = jacobian(1.0, 1.0, trig(m.q)) * m.qd + Vec2(0.01 * U(g), 0.01 * U(g));
          }
          Reference r;
          r.Xd = m.X + Vec2(0.05 * U(g), 0.05 * U(g));
          r.Xd_dot = Vec2(U(g), U(g));
          r.Xd_ddot = Vec2(U(g), U(g));
          if (k % 97 == 5) m.qd[1] = std::numeric_limits<double>::quiet_NaN();  // fault paths
          if (k % 89 == 7) m.q[0] = 1e7;
          if (xdot && k % 83 == 9) m.X_dot[0] = std::numeric_limits<double>::infinity();
          const rac_reference::ControlOutputV0& a = ref.step(m, r);
          const ControlOutput& b = (k % 2 == 0) ? now.step(m, r) : now.step(m, r, trig(m.q));
          const auto& c = gen.step(to_arm(m), task_reference(r));
          CHECK_EQ_INT(a.status, b.status);
          CHECK_EQ_INT(a.saturated, b.saturated);
          CHECK_EQ_INT(a.projected, b.projected);
          faults += status::is_fault(a.status);
          for (double d : {rel(a.tau, b.tau), rel(a.e, b.e), rel(a.e_dot, b.e_dot), rel(a.Z_x, b.Z_x), rel(a.Z_q, b.Z_q),
                           rel(a.q_dot_p, b.q_dot_p), rel(a.q_ddot_p, b.q_ddot_p), rel(a.u_a, b.u_a),
                           rel(a.u_r, b.u_r), rel(a.rho, b.rho), rel(ref.P_hat(), now.P_hat()),
                           rel(ref.joint_terms(), now.joint_terms())})
            worst = std::max(worst, d);
          worst_V = std::max(worst_V, rel(a.V, b.V));
          if (!xdot) worst_gen = std::max(worst_gen, rel(b.tau, c.tau) + rel(now.P_hat(), gen.P_hat()));
          if (cfg.adapts() && now.uses_adaptive_law())
            worst = std::max({worst, rel(ref.adaptive_law().gain(), now.adaptive_law().gain()),
                              rel(ref.adaptive_law().gram(), now.adaptive_law().gram())});
        }
        CHECK(ref.uses_adaptive_law() == now.uses_adaptive_law());
        CHECK(faults > 5);
        if (!(worst <= 1e-12 && worst_V <= 1e-12 && worst_gen == 0.0)) std::printf("failing case: %s\n", name);
        CHECK_MSG(worst <= 1e-12, "law %g, X_dot %g: worst relative difference %g", double(int(law)), double(xdot),
                  worst);
        CHECK_MSG(worst_V <= 1e-12, "V differs by %g (law %g)%g", worst_V, double(int(law)), 0.0);
        CHECK_MSG(worst_gen == 0.0, "the generic controller differs from rac::Controller by %g (law %g)%g", worst_gen,
                  double(int(law)), 0.0);
        ++cases;
      }
    }
  }
  std::printf("rac::Controller vs its previous implementation: %d configurations x laws x X_dot, 400 steps each\n",
              cases);
}

// (2): the previous controller in its own closed loop (exact measurement, as Simulation
// measures without a sensor model) against rac::simulate's log.
void test_closed_loops_against_v0() {
  const std::pair<const char*, Scenario> scenarios[] = {{"paper", paper_scenario()},
                                                        {"paper_literal", paper_literal_scenario()},
                                                        {"tuned", tuned_scenario()},
                                                        {"identify", identify_scenario()},
                                                        {"tuned, gradient", tuned_gradient()}};
  for (const auto& [name, sc0] : scenarios) {
    Scenario sc = sc0;
    const bool literal = sc.controller.regressor == RegressorForm::acceleration;
    const SimulationLog log = simulate(sc);  // stops where the state diverges (paper_literal, by design)
    rac_reference::ControllerV0 ref(sc.controller);
    Plant p(sc.arm, sc.terms, sc.substeps);
    p.set_state(sc.initial);
    const double dt = sc.controller.dt;
    double dq = 0.0, dtau = 0.0, dV = 0.0, dP = 0.0;
    const std::size_t rows = literal ? log.n : sc.steps() + 1;
    for (std::size_t k = 0; k < rows; ++k) {
      const double t = static_cast<double>(k) * dt;
      Measurement m;
      m.q = p.state().q;
      m.qd = p.state().qd;
      m.X = p.X();
      const Vec5 P_used = ref.P_hat();
      const rac_reference::ControlOutputV0& o = ref.step(m, sc.path(t), p.state_trig());
      for (int i = 0; i < 2; ++i) {
        dq = std::max(dq, std::abs(m.q[i] - log.q[2 * k + i]));
        dtau = std::max(dtau, std::abs(o.tau[i] - log.tau[2 * k + i]));
      }
      for (int i = 0; i < 5; ++i) dP = std::max(dP, rel(P_used[i], log.P_hat[5 * k + i]));
      dV = std::max(dV, rel(o.V, log.V[k]));
      if (k + 1 == rows) break;
      p.step(o.tau, dt);
    }
    std::printf("%s closed loop (%.3f s), rac::simulate vs the previous controller: max |dq| %.3g rad, |dtau| %.3g "
                "N m, dP %.3g, dV %.3g\n",
                name, static_cast<double>(rows - 1) * dt, dq, dtau, dP, dV);
    CHECK(literal ? log.n > 100 : log.n == sc.steps() + 1);
    CHECK_MSG(dq <= 1e-12, "dq %g%g%g", dq, 0.0, 0.0);
    CHECK_MSG(dtau <= 1e-12 * 35.0, "dtau %g%g%g", dtau, 0.0, 0.0);
    CHECK_MSG(dP <= 1e-12, "dP %g%g%g", dP, 0.0, 0.0);
    CHECK_MSG(dV <= 1e-12, "dV %g%g%g", dV, 0.0, 0.0);
  }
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
  // Errors name ControllerConfig's fields through rac::Controller and the mapping,
  // TaskControllerConfig's through the generic constructor.
  ControllerConfig c = tuned_scenario().controller;
  c.regressor = RegressorForm::acceleration;
  CHECK_THROWS_WITH(Controller(c), "ControllerConfig.estimator");
  CHECK_THROWS_WITH(make_two_link_task_controller(c), "ControllerConfig.estimator");
  TwoLinkTaskController::Config t = two_link_task_config(tuned_gradient().controller);
  t.alpha = -1.0;
  CHECK_THROWS_WITH(TwoLinkTaskController(TwoLinkModel(), t), "TaskControllerConfig.alpha");
  t = two_link_task_config(tuned_gradient().controller);
  t.P_hat0 = Vec5::Constant(50.0);
  CHECK_THROWS_WITH(TwoLinkTaskController(TwoLinkModel(), t), "TaskControllerConfig.P_hat0");
  t = two_link_task_config(tuned_scenario().controller);
  t.prediction_bandwidth = 2000.0;
  CHECK_THROWS_WITH(TwoLinkTaskController(TwoLinkModel(), t), "TaskControllerConfig.prediction_bandwidth");
  t = two_link_task_config(tuned_scenario().controller);
  t.consistent_block = 0;
  CHECK_THROWS_WITH(TwoLinkTaskController(TwoLinkModel(), t), "TaskControllerConfig.consistent_block");
  t = two_link_task_config(tuned_scenario().controller);
  t.Gamma_joint[3] = -1.0;
  CHECK_THROWS_WITH(TwoLinkTaskController(TwoLinkModel(), t), "TaskControllerConfig.Gamma_joint");
}

}  // namespace

int main() {
  test_steps_against_v0();
  test_closed_loops_against_v0();
  test_no_allocation();
  test_bad_config();
  return rac_test::finish("test_task_two_link");
}

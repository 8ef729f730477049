// tests/cpp/test_controller.cpp: the controller of eq. (38) one step at a time.
// The torque equals the control law written out independently; fault inputs give the
// safe torque, the fault bit and an untouched adaptive state; singular configurations
// give a bounded torque and kSingular; every bad config field throws naming itself;
// reset() restores the initial state.
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>

#include <Eigen/LU>  // determinant(), inverse() of the 2x2 references

#include "check.hpp"
#include "rac/rac.hpp"

using namespace rac;

namespace {

constexpr double kPi = 3.14159265358979323846;
const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

bool same_bits(const Vec5& a, const Vec5& b) { return std::memcmp(a.data(), b.data(), sizeof(double) * 5) == 0; }
bool same_bits(const Vec2& a, const Vec2& b) { return std::memcmp(a.data(), b.data(), sizeof(double) * 2) == 0; }

// A valid, varying input sequence near the paper's start (q2 ~ 1.3 rad, far from singular).
struct Input {
  Measurement m;
  Reference r;
};
Input valid_input(int k, bool has_X_dot = false) {
  static const Scenario sc = paper_scenario();
  Input in;
  const double t = 1e-3 * k;
  in.m.q = sc.initial.q + Vec2(0.05 * std::sin(3.0 * t), -0.04 * std::sin(2.0 * t));
  in.m.qd = Vec2(0.15 * std::cos(3.0 * t), -0.08 * std::cos(2.0 * t));
  in.m.X = forward_kinematics(1.0, 1.0, in.m.q);
  in.m.has_X_dot = has_X_dot;
  if (has_X_dot) in.m.X_dot = jacobian(1.0, 1.0, in.m.q) * in.m.qd;
  in.r = sc.path(t);
  return in;
}

// --- The law, written out again from the header's equation list -----------------
// Tolerance 1e-10 relative to the torque scale (the same formulas, different order).
void test_law_formulas() {
  std::mt19937_64 g(5);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int k = 0; k < 200; ++k) {
    ControllerConfig cfg;
    cfg.Gamma = Mat5::Identity() * 2.0;
    cfg.Gamma(0, 1) = cfg.Gamma(1, 0) = 0.5;  // non-diagonal path
    Controller c(cfg);
    const Vec5 P(U(g), U(g), U(g), 5 * U(g), 5 * U(g));
    c.set_P_hat(P);
    Measurement m;
    m.q = Vec2(kPi * U(g), 0.3 + 2.5 * std::abs(U(g)));  // q2 in [0.3, 2.8]: exact inverse
    m.qd = Vec2(2 * U(g), 2 * U(g));
    m.X = forward_kinematics(1.0, 1.0, m.q) + Vec2(0.05 * U(g), 0.05 * U(g));
    Reference r;
    r.Xd = forward_kinematics(1.0, 1.0, m.q) + Vec2(0.1 * U(g), 0.1 * U(g));
    r.Xd_dot = Vec2(U(g), U(g));
    r.Xd_ddot = Vec2(U(g), U(g));

    const Trig t = trig(m.q);
    const Mat2 J = jacobian(1.0, 1.0, t), Jinv = J.inverse();
    const Vec2 e = r.Xd - m.X, edot = r.Xd_dot - J * m.qd;
    const Vec2 qdp = Jinv * (cfg.alpha * e + r.Xd_dot);                                        // eq. (14)
    const Vec2 qddp = Jinv * (cfg.alpha * edot + r.Xd_ddot - jacobian_dot(1.0, 1.0, t, m.qd) * qdp);  // eq. (15)
    const Vec2 Z = qdp - m.qd;
    const Vec5 thk = theta(table2_known_arm());
    const Vec2 ur = cfg.rho * Z / Z.norm();
    const Vec2 tau = inverse_dynamics(thk + P, t, m.qd, qdp, qddp) + cfg.K.cwiseProduct(Z) + J.transpose() * e + ur;
    const ControlOutput& o = c.step(m, r);
    const double scale = 1.0 + tau.cwiseAbs().maxCoeff();
    CHECK_EQ_INT(o.status, status::kOk);
    CHECK_NEAR(o.tau[0], tau[0], 1e-10 * scale);
    CHECK_NEAR(o.tau[1], tau[1], 1e-10 * scale);
    CHECK_NEAR((o.Z_q - Z).norm(), 0.0, 1e-10 * (1 + Z.norm()));
    // Adaptive law, explicit Euler: P_hat+ = P_hat + dt Gamma Ysl' Z_q.
    const Vec5 Pn = P + cfg.dt * cfg.Gamma * regressor_slotine_li(t, m.qd, qdp, qddp).transpose() * Z;
    CHECK_NEAR((c.P_hat() - Pn).cwiseAbs().maxCoeff(), 0.0, 1e-12 * (1 + Pn.cwiseAbs().maxCoeff()));
  }

  // Baselines and options on one input (tolerance 1e-10 relative; exact where stated).
  const Input in = valid_input(17);
  const Trig t = trig(in.m.q);
  const Mat2 J = jacobian(1.0, 1.0, t);
  {
    ControllerConfig cfg;
    cfg.law = Law::pd_gravity;
    Controller c(cfg);
    const ControlOutput& o = c.step(in.m, in.r);
    const Vec2 e = in.r.Xd - in.m.X, edot = in.r.Xd_dot - J * in.m.qd;
    const Vec2 tau = J.transpose() * (cfg.Kp.cwiseProduct(e) + cfg.Kd.cwiseProduct(edot)) +
                     gravity(theta(table2_known_arm()), t);
    CHECK_NEAR((o.tau - tau).norm(), 0.0, 1e-10 * (1 + tau.norm()));
  }
  for (const Law law : {Law::computed_torque, Law::robust}) {
    ControllerConfig cfg;
    cfg.law = law;
    Controller c(cfg);
    c.step(in.m, in.r);
    CHECK(c.P_hat() == cfg.P_hat0);  // no adaptation
    CHECK(c.output().u_a == Vec2::Zero());
    CHECK((law == Law::robust) == (c.output().u_r.norm() > 0.0));
  }
  {
    ControllerConfig cfg;
    cfg.law = Law::adaptive;
    Controller c(cfg);
    c.step(in.m, in.r);
    CHECK(c.output().u_r == Vec2::Zero());
    CHECK(c.P_hat() != cfg.P_hat0);
  }
  {  // eq. (33) rho and the boundary layer: |u_r| = rho |Z| / max(|Z|, eps).
    ControllerConfig cfg;
    cfg.rho_mode = RhoMode::bound;
    cfg.xi_f0 = 8.5;
    cfg.xi_f1 = 2.0;
    cfg.xi_t = 1.0;
    cfg.robust_mode = RobustMode::boundary_layer;
    cfg.boundary_layer = 1e3;  // wider than any Z here: linear region
    Controller c(cfg);
    const ControlOutput& o = c.step(in.m, in.r);
    CHECK_NEAR(o.rho, 8.5 + 2.0 * in.m.qd.norm() + 1.0, 1e-14);
    CHECK_NEAR(o.u_r.norm(), o.rho * o.Z_q.norm() / 1e3, 1e-14);
  }
  {  // Measured X_dot replaces J qd (eq. 6).
    Input mi = in;
    mi.m.has_X_dot = true;
    mi.m.X_dot = Vec2(0.3, -0.2);
    Controller c;
    CHECK(same_bits(c.step(mi.m, mi.r).e_dot, Vec2(mi.r.Xd_dot - mi.m.X_dot)));
  }
  {  // Torque limit: |tau| <= tau_max and kSaturated.
    ControllerConfig cfg;
    cfg.torque_limit = true;
    cfg.tau_max = Vec2(1.0, 0.5);
    Controller c(cfg);
    const ControlOutput& o = c.step(in.m, in.r);
    CHECK(o.status & status::kSaturated);
    CHECK(std::abs(o.tau[0]) <= 1.0 && std::abs(o.tau[1]) <= 0.5);
  }
  {  // Projection: P_hat stays in the box and kProjected is reported.
    ControllerConfig cfg;
    cfg.projection = true;
    cfg.P_min = Vec5::Constant(-1e-9);
    cfg.P_max = Vec5::Constant(1e-9);
    cfg.Gamma = Mat5::Identity() * 100.0;
    Controller c(cfg);
    const ControlOutput& o = c.step(in.m, in.r);
    CHECK(o.status & status::kProjected);
    CHECK(c.P_hat().cwiseAbs().maxCoeff() <= 1e-9);
  }
  {  // V of eq. (28) with has_true_parameters, P_tilde = (theta - theta_k) - P_hat.
    ControllerConfig cfg;
    cfg.Gamma = Mat5::Identity() * 4.0;
    cfg.has_true_parameters = true;
    cfg.theta_true = theta(table1_arm());
    Controller c(cfg);
    const ControlOutput& o = c.step(in.m, in.r);
    const Vec5 Pt = cfg.theta_true - theta(table2_known_arm());
    const double V = 0.5 * o.e.squaredNorm() + 0.5 * o.Z_q.dot(mass_matrix(cfg.theta_true, t) * o.Z_q) +
                     0.5 * Pt.squaredNorm() / 4.0;
    CHECK_NEAR(o.V, V, 1e-12 * V);
  }
}

// --- Faults -------------------------------------------------------------------------
// Each of q, qd, X, X_dot (has_X_dot), Xd, Xd_dot, Xd_ddot, each component, set to NaN,
// +Inf, -Inf (kFaultNonFinite) or 1e300, -1e300, 1e7 > input_limit = 1e6 (kFaultRange):
// finite torque = G_k at the measured q (or at the last valid q when q is the bad
// field), the fault bit, P_hat bitwise unchanged, and the next valid step bitwise
// identical to that of a twin controller that never saw the fault.
void test_faults() {
  struct Bad {
    double v;
    std::uint32_t bit;
  };
  const Bad bads[] = {{kNaN, status::kFaultNonFinite}, {kInf, status::kFaultNonFinite},
                      {-kInf, status::kFaultNonFinite}, {1e300, status::kFaultRange},
                      {-1e300, status::kFaultRange},    {1e7, status::kFaultRange}};
  const Vec5 thk = theta(table2_known_arm());
  int cases = 0;
  for (const RegressorForm form : {RegressorForm::slotine_li, RegressorForm::acceleration}) {
    ControllerConfig cfg;
    cfg.regressor = form;
    cfg.qdd_filter_time_constant = form == RegressorForm::acceleration ? 0.01 : 0.0;
    cfg.fault_policy = FaultPolicy::nominal_gravity;  // pins G_k; tests/cpp/test_faults.cpp covers the others
    for (int field = 0; field < 7; ++field) {
      for (int comp = 0; comp < 2; ++comp) {
        for (const Bad& b : bads) {
          const bool xdot = field == 3;
          Controller a(cfg), twin(cfg);
          for (int k = 0; k < 20; ++k) {
            const Input in = valid_input(k, xdot);
            a.step(in.m, in.r);
            twin.step(in.m, in.r);
          }
          const Vec5 P_before = a.P_hat();
          CHECK(P_before != cfg.P_hat0);  // warm-up adapted: "unchanged" is a real check
          Input bad = valid_input(20, xdot);
          const Vec2 last_q = valid_input(19, xdot).m.q;
          Vec2* target[7] = {&bad.m.q, &bad.m.qd, &bad.m.X, &bad.m.X_dot, &bad.r.Xd, &bad.r.Xd_dot, &bad.r.Xd_ddot};
          (*target[field])[comp] = b.v;
          const ControlOutput o = a.step(bad.m, bad.r);
          ++cases;
          CHECK_MSG(all_finite(o.tau), "field %g comp %g value %g", double(field), double(comp), b.v);
          CHECK_MSG((o.status & b.bit) != 0 && status::is_fault(o.status), "field %g comp %g value %g",
                    double(field), double(comp), b.v);
          CHECK_MSG(same_bits(a.P_hat(), P_before), "field %g comp %g value %g", double(field), double(comp), b.v);
          const Vec2 G = gravity(thk, trig(field == 0 ? last_q : bad.m.q));
          CHECK_MSG(same_bits(o.tau, G), "safe torque, field %g comp %g value %g", double(field), double(comp), b.v);
          const Input next = valid_input(20, xdot);
          const Vec2 ta = a.step(next.m, next.r).tau, tb = twin.step(next.m, next.r).tau;
          CHECK_MSG(same_bits(ta, tb) && same_bits(a.P_hat(), twin.P_hat()), "recovery, field %g comp %g value %g",
                    double(field), double(comp), b.v);
        }
      }
    }
  }
  CHECK_EQ_INT(cases, 2 * 7 * 2 * 6);
  // X_dot is ignored unless has_X_dot: NaN there is no fault.
  Input in = valid_input(3, false);
  in.m.X_dot = Vec2(kNaN, kNaN);
  Controller c;
  CHECK_EQ_INT(c.step(in.m, in.r).status, status::kOk);
  // A fault before any valid sample: q unusable and no last valid q -> zero torque.
  Controller fresh;
  Input nq = valid_input(0);
  nq.m.q[0] = kNaN;
  CHECK(fresh.step(nq.m, nq.r).tau == Vec2::Zero());
  // The safe torque respects the torque limit.
  ControllerConfig lim;
  lim.torque_limit = true;
  lim.tau_max = Vec2(0.1, 0.1);
  Controller cl(lim);
  Input nr = valid_input(0);
  nr.r.Xd[0] = kNaN;
  CHECK(cl.step(nr.m, nr.r).tau.cwiseAbs().maxCoeff() <= 0.1);
}

// --- Singular configurations (docs/errata.md, C9) --------------------------------------
// q2 = 0, pi exactly and 1e-9 away, several q1, at rest and moving: finite torque,
// |tau| < 1e4 N m (the damped inverse bounds |J^+| by 1/(2 lambda) = 10 m^-1; the
// measured maximum is printed), status kSingular and no fault.
void test_singular() {
  const double q2s[] = {0.0, 1e-9, -1e-9, kPi, kPi - 1e-9, kPi + 1e-9};
  const Path path = paper_scenario().path;
  double worst = 0.0;
  int n = 0;
  for (const RegressorForm form : {RegressorForm::slotine_li, RegressorForm::acceleration}) {
    for (const double q2 : q2s) {
      for (const double q1 : {0.0, 0.7, -2.0, kPi / 2}) {
        for (const double v : {0.0, 0.5}) {
          ControllerConfig cfg;
          cfg.regressor = form;
          Controller c(cfg);
          for (int k = 0; k < 10; ++k) {
            Measurement m;
            m.q = Vec2(q1, q2);
            m.qd = Vec2(v, -v);
            m.X = forward_kinematics(1.0, 1.0, m.q);
            const ControlOutput& o = c.step(m, path(0.1 * k));
            ++n;
            CHECK(all_finite(o.tau));
            CHECK(o.status & status::kSingular);
            CHECK(!status::is_fault(o.status));
            worst = std::max(worst, o.tau.cwiseAbs().maxCoeff());
          }
        }
      }
    }
  }
  std::printf("  singular: max |tau| over %d steps = %.4g N m\n", n, worst);
  CHECK_LT(worst, 1e4);

  // The damping schedule lambda^2 = damping^2 (1 - (det/singular_det)^2) is continuous
  // at |det J| = singular_det: q_dot_p just inside and just outside differ by O(1e-9).
  const double q2 = std::asin(0.05);  // det J = sin q2 = singular_det
  Controller c;
  Measurement m;
  m.qd = Vec2(0.1, 0.2);
  Reference r = path(0.0);
  m.q = Vec2(0.4, q2 + 1e-9);
  m.X = forward_kinematics(1.0, 1.0, m.q);
  const ControlOutput o1 = c.step(m, r);
  m.q = Vec2(0.4, q2 - 1e-9);
  m.X = forward_kinematics(1.0, 1.0, m.q);
  c.reset();
  const ControlOutput o2 = c.step(m, r);
  CHECK(!(o1.status & status::kSingular) && (o2.status & status::kSingular));
  CHECK_LT((o1.q_dot_p - o2.q_dot_p).norm(), 1e-5);
}

// --- Validation: each bad field throws std::invalid_argument naming the field -------
void test_validation() {
  auto with = [](auto edit) {
    ControllerConfig c;
    edit(c);
    return c;
  };
  auto make = [](const ControllerConfig& c) { return Controller(c); };
#define BAD(edit, name) CHECK_THROWS_WITH(make(with([](ControllerConfig& c) { edit; })), "ControllerConfig." name)
  BAD(c.alpha = 0.0, "alpha");
  BAD(c.alpha = -0.4, "alpha");
  BAD(c.alpha = kNaN, "alpha");
  BAD(c.K[0] = kNaN, "K ");
  BAD(c.K[1] = 0.0, "K ");
  BAD(c.Gamma(0, 1) = 0.1, "Gamma");               // non-symmetric
  BAD(c.Gamma(2, 2) = -1.0, "Gamma");              // indefinite
  BAD(c.Gamma(0, 1) = c.Gamma(1, 0) = 2.0, "Gamma");  // symmetric, indefinite off-diagonal
  BAD(c.Gamma(4, 4) = kInf, "Gamma");
  BAD(c.P_min[2] = 2.0; c.P_max[2] = 1.0, "P_min/P_max");
  BAD(c.P_max[0] = kNaN, "P_min/P_max");
  BAD(c.projection = true; c.P_hat0[0] = 5e3, "P_hat0");
  BAD(c.P_hat0[3] = kNaN, "P_hat0");
  BAD(c.dt = 0.0, "dt");
  BAD(c.dt = -1e-3, "dt");
  BAD(c.dt = kNaN, "dt");
  BAD(c.dt = 2.0, "dt");
  BAD(c.rho = -1.0, "rho");
  BAD(c.xi_f0 = -1.0, "xi_f0");
  BAD(c.xi_f1 = kNaN, "xi_f1");
  BAD(c.xi_t = -kInf, "xi_t");
  BAD(c.boundary_layer = 0.0, "boundary_layer");
  BAD(c.known.m1 = 0.0, "known.m1");
  BAD(c.known.m2 = -0.5, "known.m2");
  BAD(c.known.l1 = kNaN, "known.l1");
  BAD(c.known.l2 = 0.0, "known.l2");
  BAD(c.known.g = -9.0, "known.g");
  BAD(c.jacobian_lengths[1] = 0.0, "jacobian_lengths");
  BAD(c.tau_max[0] = 0.0, "tau_max");
  BAD(c.qdd_filter_time_constant = -0.1, "qdd_filter_time_constant");
  BAD(c.singular_det = 0.0, "singular_det");
  BAD(c.damping = kNaN, "damping");
  BAD(c.input_limit = -1.0, "input_limit");
  BAD(c.Kp[0] = -1.0, "Kp");
  BAD(c.Kd[1] = kNaN, "Kd");
  BAD(c.theta_true[0] = kNaN, "theta_true");
  BAD(c.law = static_cast<Law>(9), "law");
  BAD(c.rho_mode = static_cast<RhoMode>(2), "rho_mode");
  BAD(c.robust_mode = static_cast<RobustMode>(-1), "robust_mode");
  BAD(c.regressor = static_cast<RegressorForm>(3), "regressor");
#undef BAD
  // A Gamma that is not SPD is fine for a law that does not adapt (it is unused).
  ControllerConfig ct;
  ct.law = Law::computed_torque;
  ct.Gamma(2, 2) = -1.0;
  bool ok = true;
  try {
    Controller c(ct);
  } catch (...) {
    ok = false;
  }
  CHECK(ok);
  // Scenario validation names its own fields.
  Scenario sc = paper_scenario();
  sc.duration = -1.0;
  CHECK_THROWS_WITH(Simulation(sc), "Scenario.duration");
  sc = paper_scenario();
  sc.sensor.x_noise_std = -1.0;
  CHECK_THROWS_WITH(Simulation(sc), "Scenario.sensor.x_noise_std");
  sc = paper_scenario();
  sc.controller.alpha = 0.0;
  CHECK_THROWS_WITH(Simulation(sc), "ControllerConfig.alpha");
}

// --- reset() ---------------------------------------------------------------------------
// After reset(), P_hat == P_hat0 bitwise and the same inputs give bitwise the same outputs
// (for both regressor forms: the backward-difference filter state is cleared too).
void test_reset() {
  for (const RegressorForm form : {RegressorForm::slotine_li, RegressorForm::acceleration}) {
    ControllerConfig cfg;
    cfg.regressor = form;
    cfg.qdd_filter_time_constant = 0.005;
    cfg.P_hat0 = Vec5(0.1, 0.2, 0.3, 1.0, 2.0);
    Controller c(cfg);
    std::array<Vec2, 300> first;
    std::array<std::uint32_t, 300> st;
    for (int k = 0; k < 300; ++k) {
      const Input in = valid_input(k);
      first[k] = c.step(in.m, in.r).tau;
      st[k] = c.output().status;
    }
    CHECK(!same_bits(c.P_hat(), cfg.P_hat0));
    c.reset();
    CHECK(same_bits(c.P_hat(), cfg.P_hat0));
    int diff = 0;
    for (int k = 0; k < 300; ++k) {
      const Input in = valid_input(k);
      const ControlOutput& o = c.step(in.m, in.r);
      if (!same_bits(o.tau, first[k]) || o.status != st[k]) ++diff;
    }
    CHECK_EQ_INT(diff, 0);
  }
}

}  // namespace

int main() {
  test_law_formulas();
  test_faults();
  test_singular();
  test_validation();
  test_reset();
  return rac_test::finish("test_controller");
}

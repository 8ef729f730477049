// tests/cpp/test_plant.cpp: the simulated arm of eq. (1) and its inputs.
// RK4 order (error ratio ~16 when h halves), energy conservation without friction,
// dissipation with viscous friction, forward dynamics inverts inverse dynamics,
// substeps, the unstructured terms of Table 1 (docs/errata.md, A6), the paths'
// derivatives, and the validation messages.
#include <cmath>
#include <cstdio>
#include <random>

#include "check.hpp"
#include "rac/arm_parameters.hpp"
#include "rac/dynamics.hpp"
#include "rac/kinematics.hpp"
#include "rac/path.hpp"
#include "rac/plant.hpp"

using namespace rac;

namespace {

// Total energy of the frictionless arm: 1/2 qd' M qd + U, U = th5 s1 + th4 s12 (G = dU/dq).
double energy(const Plant& p) {
  const Vec5& th = p.theta_true();
  const Trig t = trig(p.state().q);
  const Vec2& qd = p.state().qd;
  return 0.5 * qd.dot(mass_matrix(th, t) * qd) + th[4] * t.s1 + th[3] * t.s12;
}

PlantState smooth_start() {
  PlantState s;
  s.q = Vec2(0.3, 1.2);  // away from the singular q2 = 0, pi
  s.qd = Vec2(1.5, -1.0);  // away from rest: all terms of C qd act
  return s;
}

PlantState integrate(double h, int steps, const Vec2& tau) {
  Plant p(table1_arm(), UnstructuredTerms::none());
  p.set_state(smooth_start());
  for (int k = 0; k < steps; ++k) p.step(tau, h);
  return p.state();
}

double state_error(const PlantState& a, const PlantState& b) {
  return std::max((a.q - b.q).cwiseAbs().maxCoeff(), (a.qd - b.qd).cwiseAbs().maxCoeff());
}

// RK4 is fourth order: global error ~ C h^4, so halving h divides it by 16.
// T = 1 s, h = 0.02 and 0.01 s against a reference with h/64; tolerance: ratio in [12, 20]
// (the h^5 term and the reference's own error, ~1e-7 of e(h/2), shift it by < 25 %).
void test_rk4_order() {
  for (const Vec2& tau : {Vec2(0.0, 0.0), Vec2(3.0, -1.0)}) {
    const double h = 0.02, T = 1.0;
    const int n = static_cast<int>(std::lround(T / h));
    const PlantState ref = integrate(h / 64, 64 * n, tau);
    const double e1 = state_error(integrate(h, n, tau), ref);
    const double e2 = state_error(integrate(h / 2, 2 * n, tau), ref);
    const double ratio = e1 / e2;
    std::printf("  RK4 tau=(%g,%g): e(h)=%.3g e(h/2)=%.3g ratio=%.2f\n", tau[0], tau[1], e1, e2, ratio);
    CHECK_MSG(ratio >= 12.0 && ratio <= 20.0, "ratio %.4g (e1 %.3g, e2 %.3g)", ratio, e1, e2);
    CHECK(e2 > 1e-13);  // the errors are above roundoff, so the ratio means something
  }
  // substeps: Plant(..., 64).step(tau, h) is exactly 64 steps of h/64 (bitwise).
  Plant a(table1_arm(), UnstructuredTerms::none(), 64), b(table1_arm(), UnstructuredTerms::none(), 1);
  a.set_state(smooth_start());
  b.set_state(smooth_start());
  for (int k = 0; k < 10; ++k) {
    a.step(Vec2(1.0, 2.0), 0.02);
    for (int i = 0; i < 64; ++i) b.step(Vec2(1.0, 2.0), 0.02 / 64);
  }
  CHECK(a.state().q == b.state().q && a.state().qd == b.state().qd);
  CHECK_NEAR(a.time(), 0.2, 1e-12);
}

// Frictionless, gravity-only, tau = 0: energy is conserved. RK4 with h = 1 ms over
// 10 s of a swinging arm drifts by O(h^4) per unit time; measured ~1e-10 relative,
// tolerance 1e-8 relative to the energy scale (|E| + swing of U).
void test_energy() {
  Plant p(table1_arm(), UnstructuredTerms::none());
  p.set_state(smooth_start());
  const double E0 = energy(p);
  const double scale = std::abs(E0) + 2.0 * (theta(table1_arm())[3] + theta(table1_arm())[4]);
  double worst = 0.0;
  for (int k = 0; k < 10000; ++k) {
    p.step(Vec2::Zero(), 1e-3);
    worst = std::max(worst, std::abs(energy(p) - E0));
  }
  std::printf("  energy drift over 10 s (h = 1 ms): %.3g J (relative %.3g)\n", worst, worst / scale);
  CHECK_LE(worst, 1e-8 * scale);
  CHECK(std::abs(p.state().qd.norm()) > 0.1);  // it did move

  // Viscous friction only (F_d = 2): dE/dt = -qd' F_d qd <= 0. Per 1 ms step the
  // integration error is ~1e-14 J; tolerance 1e-10 J per step.
  UnstructuredTerms visc = UnstructuredTerms::none();
  visc.F_d = Vec2(2.0, 2.0);
  Plant d(table1_arm(), visc);
  d.set_state(smooth_start());
  double E = energy(d);
  int increases = 0;
  for (int k = 0; k < 5000; ++k) {
    d.step(Vec2::Zero(), 1e-3);
    const double En = energy(d);
    if (En > E + 1e-10) ++increases;
    E = En;
  }
  CHECK_EQ_INT(increases, 0);
  CHECK_LT(E, E0 - 1.0);  // and it really dissipated
}

// Forward dynamics inverts eq. (1): M qdd + C qd + G + dA(t, qd) = tau; tolerance
// 1e-10 relative to the torque scale (a 2x2 solve with cond(M) <~ 1e2).
void test_forward_dynamics() {
  std::mt19937_64 g(99);
  std::uniform_real_distribution<double> U(-5.0, 5.0), A(-3.14159, 3.14159);
  for (int model = 0; model < 2; ++model) {
    UnstructuredTerms terms;
    terms.coulomb = model == 0 ? CoulombModel::sign : CoulombModel::tanh;
    terms.T_d.sin_amplitude = Vec2(1.0, -2.0);
    terms.T_d.sin_omega = 3.0;
    const Plant p(table1_arm(), terms);
    int bad = 0;
    for (int k = 0; k < 1000; ++k) {
      Vec2 q(A(g), A(g));
      if (std::abs(std::sin(q[1])) < 0.05) q[1] = 0.5;  // M is well conditioned anyway; keep cond moderate
      const Vec2 qd(U(g), U(g)), tau(10 * U(g), 10 * U(g));
      const double t = 0.1 * k;
      const Vec2 qdd = p.acceleration(t, q, qd, tau);
      const Trig tr = trig(q);
      const Vec2 lhs = inverse_dynamics(p.theta_true(), tr, qd, qd, qdd) + terms(t, qd);
      if (!((lhs - tau).cwiseAbs().maxCoeff() <= 1e-10 * (1.0 + tau.cwiseAbs().maxCoeff() + 50.0))) ++bad;
    }
    CHECK_EQ_INT(bad, 0);
  }
}

// Table 1 read as docs/errata.md, A6: dA = 2 qd + 1 sign(qd) + 5 (exact arithmetic).
void test_unstructured() {
  const UnstructuredTerms u;
  const Vec2 d = u(0.0, Vec2(1.0, -1.0));
  CHECK_NEAR(d[0], 8.0, 0.0);
  CHECK_NEAR(d[1], 2.0, 0.0);
  const Vec2 z = u(3.0, Vec2::Zero());  // sign(0) = 0
  CHECK_NEAR(z[0], 5.0, 0.0);
  CHECK_NEAR(z[1], 5.0, 0.0);
  UnstructuredTerms s = u;
  s.coulomb = CoulombModel::tanh;
  s.coulomb_eps = 0.01;
  CHECK_NEAR(s(0.0, Vec2(0.01, 0.0))[0], 5.0 + 0.02 + std::tanh(1.0), 1e-15);
  Disturbance td;
  td.constant = Vec2::Zero();
  td.step_amplitude = Vec2(2.0, 0.0);
  td.step_time = 1.0;
  td.sin_amplitude = Vec2(0.0, 3.0);
  td.sin_omega = 2.0;
  CHECK_NEAR(td(0.999)[0], 0.0, 0.0);
  CHECK_NEAR(td(1.0)[0], 2.0, 0.0);
  CHECK_NEAR(td(0.5)[1], 3.0 * std::sin(1.0), 1e-15);
  const UnstructuredTerms n = UnstructuredTerms::none();
  CHECK(n(1.0, Vec2(3.0, -2.0)) == Vec2::Zero());
}

// Paths: Xd_dot and Xd_ddot are the derivatives of Xd (central differences, h = 1e-5:
// truncation ~1e-10, roundoff ~1e-11 / 1e-6; tolerances 1e-8 and 1e-5).
void test_paths() {
  const Path paths[3] = {Path::circle(Vec2(1.0, 1.0), 0.2, 1.0, 0.3),
                         Path::lissajous(Vec2(1.0, 0.8), Vec2(0.2, 0.1), Vec2(1.0, 2.0), Vec2(0.1, 0.2)),
                         Path::point_to_point(Vec2(1.2, 1.0), Vec2(1.0, 1.2), 2.0)};
  for (const Path& p : paths) {
    int bad = 0;
    for (int k = 1; k < 400; ++k) {
      const double t = 0.00737 * k, h = 1e-5;
      const Reference r = p(t), rp = p(t + h), rm = p(t - h);
      if (!(((rp.Xd - rm.Xd) / (2 * h) - r.Xd_dot).cwiseAbs().maxCoeff() <= 1e-8)) ++bad;
      if (!(((rp.Xd_dot - rm.Xd_dot) / (2 * h) - r.Xd_ddot).cwiseAbs().maxCoeff() <= 1e-5)) ++bad;
    }
    CHECK_EQ_INT(bad, 0);
  }
  // The quintic starts and ends at rest.
  const Reference r0 = paths[2](0.0), r1 = paths[2](2.0), r2 = paths[2](5.0);
  CHECK(r0.Xd == Vec2(1.2, 1.0) && r0.Xd_dot == Vec2::Zero() && r0.Xd_ddot == Vec2::Zero());
  CHECK((r1.Xd - Vec2(1.0, 1.2)).cwiseAbs().maxCoeff() <= 1e-15 && r2.Xd_dot == Vec2::Zero());
}

void test_validation() {
  ArmParameters bad = table1_arm();
  bad.m1 = -1.0;
  CHECK_THROWS_WITH(Plant(bad), "Plant.arm.m1");
  bad = table1_arm();
  bad.l2 = std::nan("");
  CHECK_THROWS_WITH(Plant(bad), "Plant.arm.l2");
  bad = table1_arm();
  bad.g = -9.8;
  CHECK_THROWS_WITH(Plant(bad), "Plant.arm.g");
  UnstructuredTerms t;
  t.F_d = Vec2(-1.0, 0.0);
  CHECK_THROWS_WITH(Plant(table1_arm(), t), "Plant.terms.F_d");
  t = UnstructuredTerms{};
  t.coulomb_eps = 0.0;
  CHECK_THROWS_WITH(Plant(table1_arm(), t), "Plant.terms.coulomb_eps");
  t = UnstructuredTerms{};
  t.T_d.constant[1] = INFINITY;
  CHECK_THROWS_WITH(Plant(table1_arm(), t), "Plant.terms.T_d.constant");
  CHECK_THROWS_WITH(Plant(table1_arm(), UnstructuredTerms{}, 0), "Plant.substeps");
  Path p = Path::circle(Vec2(1.0, 1.0), -0.2, 1.0);
  CHECK_THROWS_WITH(p.validate(), "Path.radius");
  p = Path::point_to_point(Vec2(1.0, 1.0), Vec2(1.0, 1.2), 0.0);
  CHECK_THROWS_WITH(p.validate(), "Path.duration");
}

}  // namespace

int main() {
  test_rk4_order();
  test_energy();
  test_forward_dynamics();
  test_unstructured();
  test_paths();
  test_validation();
  return rac_test::finish("test_plant");
}

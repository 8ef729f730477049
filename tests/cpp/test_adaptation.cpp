// tests/cpp/test_adaptation.cpp: the estimators of rac/adaptation/ (docs/adaptation.md).
// Identities (momentum and Lagrange regressors, the filtered torque model, the
// pseudo-inertia maps), laws (gradient bitwise, dead zone, leakage, composite
// convergence and stability, the consistent law keeps J > 0 and identifies a rigid
// body), bounds from priors, the closed-loop outcomes of `tuned` and `identify`, and
// zero allocations in the real-time calls.
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <Eigen/Eigenvalues>

#include "alloc_count.hpp"
#include "check.hpp"
#include "rac/adaptation/bounds.hpp"
#include "rac/adaptation/composite.hpp"
#include "rac/adaptation/consistent.hpp"
#include "rac/adaptation/excitation.hpp"
#include "rac/adaptation/filtered_regressor.hpp"
#include "rac/adaptation/gradient.hpp"
#include "rac/rac.hpp"
#include "reference/composite_law_v0.hpp"

using namespace rac;
using namespace rac::adaptation;

namespace {

std::mt19937_64 rng(20101);
double uni(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }

// Y_M theta = M qd and Y_2 theta = G - C^T qd on random states and parameters.
void test_two_link_regressors() {
  double worst = 0.0;
  for (int k = 0; k < 200; ++k) {
    const Vec2 q(uni(-3, 3), uni(-3, 3)), qd(uni(-5, 5), uni(-5, 5));
    Vec5 th;
    for (int i = 0; i < 5; ++i) th[i] = uni(0.1, 20);
    const Trig t = trig(q);
    const Vec2 Mqd = mass_matrix(th, t) * qd;
    const Vec2 L = gravity(th, t) - coriolis_matrix(th, t, qd).transpose() * qd;
    worst = std::max(worst, (two_link_momentum_regressor(t, qd) * th - Mqd).cwiseAbs().maxCoeff());
    worst = std::max(worst, (two_link_lagrange_regressor(t, qd) * th - L).cwiseAbs().maxCoeff());
  }
  std::printf("  Y_M, Y_2 identities: max residual %.3g\n", worst);
  CHECK_LT(worst, 1e-11);
}

// The filtered torque model h * tau = W_f theta holds along a closed loop without
// unstructured terms: the residual, relative to |h * tau|, is O(dt) (measured 2e-4 max).
void test_filtered_identity() {
  Scenario sc = tuned_scenario();
  sc.terms = UnstructuredTerms::none();
  ControllerConfig c = sc.controller;
  Controller ctl(c);
  Plant p(sc.arm, sc.terms, 1);
  p.set_state(sc.initial);
  const Vec5 th = theta(sc.arm);
  double worst = 0.0, scale = 0.0;
  for (int k = 0; k <= 3000; ++k) {
    const double t = k * c.dt;
    Measurement m;
    m.q = p.state().q;
    m.qd = p.state().qd;
    m.X = p.X();
    const ControlOutput& o = ctl.step(m, sc.path(t));
    const auto& F = ctl.filtered_model();
    if (t >= 0.5) {
      const Vec2 pred = F.W_f().leftCols<5>() * th;
      worst = std::max(worst, (F.tau_f() - pred).cwiseAbs().maxCoeff());
      scale = std::max(scale, F.tau_f().cwiseAbs().maxCoeff());
    }
    p.step(o.tau, c.dt);
  }
  std::printf("  filtered torque model: max |h*tau - W_f theta| = %.3g N m (max |h*tau| %.3g)\n", worst, scale);
  CHECK(scale > 1.0);
  CHECK_LT(worst, 2e-3 * scale);
}

// Gradient law: without modifications it is P + dt Gamma W^T s (bitwise); the dead
// zone stops it for |s| <= delta; sigma leakage with W = 0 decays to P_0 at rate sigma Gamma.
void test_gradient_law() {
  GradientLaw<2, 5>::Config c;
  c.Gamma.diagonal() << 1, 2, 3, 4, 5;
  GradientLaw<2, 5> g(c);
  Mat25 W;
  W.setRandom();
  const Vec2 s(0.3, -0.2);
  Vec5 P = Vec5::Constant(0.1), ref = P;
  g.update(P, W, s, 1e-3);
  ref += 1e-3 * c.Gamma.diagonal().cwiseProduct(W.transpose() * s);
  CHECK(P == ref);

  c.modification.dead_zone = 0.5;
  GradientLaw<2, 5> gd(c);
  Vec5 P2 = ref;
  const UpdateInfo info = gd.update(P2, W, s, 1e-3);
  CHECK(info.dead);
  CHECK(P2 == ref);

  GradientLaw<2, 5>::Config cs;
  cs.modification.leakage = Leakage::sigma;
  cs.modification.leakage_gain = 2.0;
  cs.center = Vec5::Constant(1.0);
  GradientLaw<2, 5> gs(cs);
  Vec5 P3 = Vec5::Zero();
  for (int k = 0; k < 1000; ++k) gs.update(P3, Mat25::Zero(), Vec2::Zero(), 1e-3);
  // explicit Euler of P' = -2 (P - 1) over 1 s: 1 - (1 - 2e-3)^1000
  CHECK_NEAR(P3[0], 1.0 - std::pow(1.0 - 2e-3, 1000), 1e-12);

  c.modification.dead_zone = 0.0;
  c.box.enabled = true;
  c.box.lo = Vec5::Constant(-0.01);
  c.box.hi = Vec5::Constant(0.01);
  GradientLaw<2, 5> gb(c);
  Vec5 P4 = Vec5::Zero();
  bool projected = false;
  for (int k = 0; k < 100; ++k) projected |= gb.update(P4, W, s, 1e-2).projected;
  CHECK(projected);
  CHECK(c.box.contains(P4));
}

// Composite law on a linear regression y = W theta* (s = 0). Constant gain: the
// backward-Euler prediction step never increases the error in the Gamma^-1 norm, even
// with kappa = 1e5 (explicit Euler diverges there: dt kappa Gamma |W|^2 ~ 1e4).
// Bounded-gain forgetting: converges (measured 0.27 % after 10 s); Gamma stays symmetric
// positive definite and below its bound.
void test_composite_law() {
  const Vec5 star(0.6, 0.6, 0.87, 5.75, 8.26);
  auto regressor_at = [](double t) {
    Mat25 W;
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 5; ++j) W(i, j) = std::sin((1.3 + 0.7 * j + 0.31 * i) * t + j + 2 * i) + 0.2 * (i == j);
    return W;
  };
  {
    CompositeLaw<2, 5>::Config c;
    c.Gamma.diagonal() << 0.1, 0.1, 0.8, 10, 70;
    c.prediction_gain = 1e5;
    CompositeLaw<2, 5> law(c);
    const Mat5 Gi = c.Gamma.inverse();
    Vec5 P = Vec5::Zero();
    double prev = (P - star).dot(Gi * (P - star)), worst_rise = 0.0;
    for (int k = 0; k < 10000; ++k) {
      const Mat25 W = regressor_at(k * 1e-3);
      law.update(P, Mat25::Zero(), Vec2::Zero(), W, W * star, 1e-3);
      const double now = (P - star).dot(Gi * (P - star));
      worst_rise = std::max(worst_rise, now - prev);
      prev = now;
    }
    std::printf("  composite (constant gain, kappa 1e5): Gamma^-1-norm error %.3g (from %.3g), largest rise %.3g\n",
                std::sqrt(prev), std::sqrt(star.dot(Gi * star)), worst_rise);
    CHECK(P.allFinite());
    CHECK_LE(worst_rise, 1e-12 * star.dot(Gi * star));
    CHECK_LT(prev, 0.5 * star.dot(Gi * star));
  }
  {
    CompositeLaw<2, 5>::Config c;
    c.Gamma.diagonal() << 0.1, 0.1, 0.8, 10, 70;
    c.prediction_gain = 100.0;
    c.gain_update = GainUpdate::bounded_forgetting;
    c.forgetting = 0.2;
    c.gain_bound = 1e3;
    CompositeLaw<2, 5> law(c);
    Vec5 P = Vec5::Zero();
    for (int k = 0; k < 10000; ++k) {
      const Mat25 W = regressor_at(k * 1e-3);
      law.update(P, Mat25::Zero(), Vec2::Zero(), W, W * star, 1e-3);
    }
    const double err = ((P - star).cwiseQuotient(star)).cwiseAbs().maxCoeff();
    Eigen::SelfAdjointEigenSolver<Mat5> es(law.gain());
    std::printf("  composite (bounded-gain forgetting): max relative error after 10 s %.3g, gain eigenvalues [%.3g, %.3g]\n",
                err, es.eigenvalues()[0], es.eigenvalues()[4]);
    CHECK_LT(err, 1e-2);
    CHECK(es.eigenvalues()[0] > 0.0);
    CHECK_LE(law.gain().norm(), c.gain_bound * (1.0 + 1e-9));
    CHECK_LT((law.gain() - law.gain().transpose()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

// Bounds from the stated priors contain the true arm (and the 1.5 m2 payload arm) without
// being built from it; P = 0 (the nominal model) is inside; tuned uses exactly this box.
void test_bounds() {
  Vec5 lo, hi;
  two_link_theta_bounds(table2_known_arm(), TwoLinkPrior{}, lo, hi);
  ArmParameters heavy = table1_arm();
  heavy.m2 *= 1.5;
  for (const ArmParameters& a : {table1_arm(), heavy}) {
    const Vec5 th = theta(a);
    CHECK((th.array() >= lo.array()).all() && (th.array() <= hi.array()).all());
    CHECK(two_link_consistent(th));
  }
  const ParameterBox<5> box = two_link_P_box(table2_known_arm(), TwoLinkPrior{});
  CHECK(box.contains(Vec5::Zero()));
  const ControllerConfig c = tuned_scenario().controller;
  CHECK(c.P_min == box.lo);
  CHECK(c.P_max == box.hi);
  CHECK(!two_link_consistent(Vec5(1.0, 2.0, 1.0, 0.0, 0.0)));
  bool threw = false;
  try {
    TwoLinkPrior bad;
    bad.mass_factor = 0.5;
    two_link_theta_bounds(table2_known_arm(), bad, lo, hi);
  } catch (const std::invalid_argument& e) {
    threw = std::string(e.what()).find("mass_factor") != std::string::npos;
  }
  CHECK(threw);
}

// pseudo-inertia maps: round trip, adjoint identity, consistency of physical bodies.
void test_pseudo_inertia() {
  double worst = 0.0;
  for (int k = 0; k < 100; ++k) {
    Params10 p, y;
    p.setRandom();
    y.setRandom();
    worst = std::max(worst, (from_pseudo_inertia(pseudo_inertia(p)) - p).cwiseAbs().maxCoeff());
    worst = std::max(worst, std::abs((drive_matrix(y) * pseudo_inertia(p)).trace() - y.dot(p)));
  }
  CHECK_LT(worst, 1e-12);
  const Params10 ball = pseudo_inertia_ball(2.0, Eigen::Vector3d(0.05, 0.0, 0.02), 0.05);
  CHECK(is_consistent(ball));
  CHECK_NEAR(ball[0], 2.0, 1e-15);
  // I_zz of a ball about its centre is 2/5 m r^2; about the origin add m (cx^2 + cy^2)
  CHECK_NEAR(ball[9], 0.4 * 2.0 * 0.05 * 0.05 + 2.0 * 0.05 * 0.05, 1e-14);
  Params10 bad = ball;
  bad[9] = -1.0;  // negative inertia
  CHECK(!is_consistent(bad));
  RigidBodyPrior prior = RigidBodyPrior::around(2.0, 0.0, 2.0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(0.1));
  CHECK(project_consistent(bad, prior));
  CHECK(is_consistent(bad, 1e-9));
}

// Wrench of a rigid body (body frame, origin O) with twist (w, v_O) and acceleration
// (dw, a_O - g): f = m a + dw x h + w x (w x h), n = I_O dw + w x I_O w + h x a.
Eigen::Matrix<double, 6, 1> wrench(const Params10& p, const Eigen::Vector3d& w, const Eigen::Vector3d& dw,
                                   const Eigen::Vector3d& a) {
  Eigen::Matrix3d I;
  I << p[4], p[5], p[7], p[5], p[6], p[8], p[7], p[8], p[9];
  const Eigen::Vector3d h = p.segment<3>(1);
  Eigen::Matrix<double, 6, 1> out;
  out.head<3>() = p[0] * a + dw.cross(h) + w.cross(w.cross(h));
  out.tail<3>() = I * dw + w.cross(I * w) + h.cross(a);
  return out;
}

// The consistent law identifies a 2 kg payload with its centre of mass 58 mm off the
// flange from measured wrenches (drive W^T eps, eps = measured - predicted), starting
// from a 1 kg ball at the origin; both modes stay physically consistent at every step.
// Projected gradient (gamma 0.3): mass within 1 %, CoM within 1 mm after 20 s (measured
// 0.01 %, 0.7 mm). Natural gradient (gamma 5, the largest stable for the mass direction
// at 1 kHz): mass within 1 %, the CoM only halves its error in 20 s (measured 28 mm left):
// the log-det metric J (x) J moves h about Sigma / m ~ 0.005 times slower than m.
void test_consistent_identification() {
  const Params10 truth = pseudo_inertia_ball(2.0, Eigen::Vector3d(0.0, 0.05, 0.03), 0.04);
  for (int mode = 0; mode < 2; ++mode) {
    ConsistentLaw<6, 1>::Config c;
    c.mode = mode == 0 ? ConsistentMode::bregman : ConsistentMode::projected;
    c.gamma[0] = mode == 0 ? 5.0 : 0.3;
    c.prior[0] = RigidBodyPrior::around(2.0, 0.0, 3.0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(0.1));
    ConsistentLaw<6, 1> law(c);
    Params10 est = pseudo_inertia_ball(1.0, Eigen::Vector3d::Zero(), 0.05);
    bool always = true;
    double t = 0.0;
    for (int k = 0; k < 20000; ++k, t += 1e-3) {
      const Eigen::Vector3d w(std::sin(1.1 * t), std::cos(0.7 * t), 0.5 * std::sin(1.9 * t + 1));
      const Eigen::Vector3d dw(1.1 * std::cos(1.1 * t), -0.7 * std::sin(0.7 * t), 0.95 * std::cos(1.9 * t + 1));
      const Eigen::Vector3d a = Eigen::Vector3d(std::sin(0.5 * t), std::cos(1.3 * t), 9.81 + std::sin(2.1 * t));
      Eigen::Matrix<double, 6, 10> Y;
      for (int j = 0; j < 10; ++j) Y.col(j) = wrench(Params10::Unit(j), w, dw, a);
      const Eigen::Matrix<double, 6, 1> eps = wrench(truth, w, dw, a) - Y * est;
      law.update(est, Y, eps, 1e-3);
      always &= is_consistent(est, 1e-9);
    }
    const double dm = std::abs(est[0] - truth[0]) / truth[0];
    const double dc = (est.segment<3>(1) / est[0] - truth.segment<3>(1) / truth[0]).norm();
    std::printf("  consistent law (%s): mass error %.3g %%, CoM error %.3g mm, consistent throughout: %d\n",
                mode == 0 ? "bregman" : "projected", 100 * dm, 1e3 * dc, int(always));
    CHECK(always);
    CHECK_LT(dm, 0.01);
    CHECK_LT(dc, mode == 0 ? 0.035 : 1e-3);
  }
}

double max_err_after(const SimulationLog& L, double t0) {
  double m = 0.0;
  for (std::size_t i = 0; i < L.n; ++i)
    if (L.t[i] >= t0) m = std::max(m, std::max(std::abs(L.e[2 * i]), std::abs(L.e[2 * i + 1])));
  return m;
}
double projected_fraction_after(const SimulationLog& L, double t0) {
  std::size_t n = 0, p = 0;
  for (std::size_t i = 0; i < L.n; ++i)
    if (L.t[i] >= t0) {
      ++n;
      p += (L.status[i] & status::kProjected) != 0;
    }
  return double(p) / double(n);
}

// `tuned` (bounds from priors) with and without the projection; `identify`: every base
// parameter within 10 % of its true value at 10 s (measured 2.4 %).
void test_closed_loop() {
  const SimulationLog L = simulate(tuned_scenario());
  Scenario np = tuned_scenario();
  np.controller.projection = false;
  const SimulationLog N = simulate(np);
  std::printf("  tuned: max|e| after 1 s %.3g mm (no projection %.3g mm), projected on %.3g %% of samples after 1 s\n",
              1e3 * max_err_after(L, 1.0), 1e3 * max_err_after(N, 1.0), 100 * projected_fraction_after(L, 1.0));
  CHECK_LT(max_err_after(L, 1.0), 1e-3);
  CHECK_LT(max_err_after(N, 1.0), 1e-3);
  CHECK_LT(projected_fraction_after(L, 1.0), 0.05);

  const Scenario id = identify_scenario();
  const SimulationLog I = simulate(id);
  const Vec5 P = theta(id.arm) - theta(id.controller.known);
  double worst = 0.0;
  for (int j = 0; j < 5; ++j) worst = std::max(worst, std::abs(I.P_hat[5 * (I.n - 1) + j] - P[j]) / std::abs(P[j]));
  std::printf("  identify: worst relative error of P_hat at 10 s %.3g %%\n", 100 * worst);
  CHECK_LT(worst, 0.10);
  CHECK_LT(max_err_after(I, 1.0), 1e-3);
}

// Excitation: the Gram matrix of the filtered regressor is far better conditioned on the
// exciting path than on the circle (its P block).
void test_excitation() {
  double cond[2];
  for (int k = 0; k < 2; ++k) {
    const Scenario sc = k == 0 ? tuned_scenario() : identify_scenario();
    Controller ctl(sc.controller);
    Plant p(sc.arm, sc.terms, 1);
    p.set_state(sc.initial);
    for (int i = 0; i <= 10000; ++i) {
      Measurement m;
      m.q = p.state().q;
      m.qd = p.state().qd;
      m.X = p.X();
      const ControlOutput& o = ctl.step(m, sc.path(i * sc.controller.dt));
      p.step(o.tau, sc.controller.dt);
    }
    const Mat5 G = ctl.adaptive_law().gram().topLeftCorner<5, 5>();
    cond[k] = ExcitationMonitor<2, 5>::condition(G);
  }
  std::printf("  Gram condition number of the P block: circle %.3g, exciting path %.3g\n", cond[0], cond[1]);
  CHECK(std::isfinite(cond[1]));
  CHECK_LT(cond[1], 0.6 * cond[0]);
}

// No allocation in Controller::step (composite, joint terms, bounded-gain forgetting)
// nor in the consistent law's update.
void test_no_allocation() {
  const Scenario sc = identify_scenario();
  Controller ctl(sc.controller);
  Measurement m;
  m.q = sc.initial.q;
  m.X = forward_kinematics(1.0, 1.0, m.q);
  ctl.step(m, sc.path(0.0));
  ConsistentLaw<6, 1>::Config c;
  c.gamma[0] = 1.0;
  ConsistentLaw<6, 1> law(c);
  Params10 est = pseudo_inertia_ball(1.0, Eigen::Vector3d::Zero(), 0.05);
  Eigen::Matrix<double, 6, 10> Y;
  Y.setOnes();
  Eigen::Matrix<double, 6, 1> e;
  e.setConstant(0.1);
  rac_alloc_count::start();
  for (int k = 1; k < 200; ++k) {
    m.qd = Vec2(0.01 * k, -0.01 * k);
    ctl.step(m, sc.path(k * 1e-3));
    law.update(est, Y, e, 1e-3);
  }
  const long calls = rac_alloc_count::stop();
  std::printf("  allocations in 199 composite steps + consistent updates: %ld\n", calls);
  if (calls >= 0) CHECK(calls == 0);
}

}  // namespace

// Issue 24: the composite update written for its fixed sizes equals the update before it
// (tests/cpp/reference/composite_law_v0.hpp, Eigen's default products and LDLT::solve).
// (1) symmetric_solve_in_place (N = 2 written out) against Eigen's LDLT on random
// symmetric positive definite systems, either pivot order, 1 + 11 right-hand sides;
// (2) CompositeLaw<2, 11> against the old update over 3000 random periods for every
// branch (bounded forgetting with zero gain rows as in `tuned`, constant gain, kappa = 0,
// dead zone, sigma leakage, normalisation, box, freeze): P_hat, Gamma, Gram matrix and
// prediction error to 1e-12 relative (the closed loops of the shipped scenarios replay
// the old law in tests/cpp/test_task_two_link.cpp).
void test_composite_matches_reference() {
  using Rhs = Eigen::Matrix<double, 2, 12>;
  double worst_solve = 0.0;
  bool solve_bitwise = true;
  int swapped = 0;
  for (int t = 0; t < 2000; ++t) {
    Eigen::Matrix2d A = Eigen::Matrix2d::Random();
    Eigen::Matrix2d S = std::pow(10.0, uni(-3.0, 3.0)) * (A * A.transpose());
    S.diagonal().array() += 1.0;
    swapped += S(1, 1) > S(0, 0);
    Rhs B = Rhs::Random();
    Rhs X = B;
    symmetric_solve_in_place(S, X);
    const Rhs Y = Eigen::LDLT<Eigen::Matrix2d>(S).solve(B);
    solve_bitwise &= X == Y;
    worst_solve = std::max(worst_solve, (X - Y).cwiseAbs().maxCoeff() / (1.0 + Y.cwiseAbs().maxCoeff()));
  }
  std::printf("  symmetric_solve_in_place<2> vs Eigen LDLT: %s (worst %.3g; %d of 2000 with the pivots swapped)\n",
              solve_bitwise ? "bitwise" : "not bitwise", worst_solve, swapped);
  CHECK_LE(worst_solve, 1e-15);
  CHECK(swapped > 100);
  {  // N = 3 takes Eigen's LDLT
    Eigen::Matrix3d A = Eigen::Matrix3d::Random();
    Eigen::Matrix3d S = A * A.transpose() + Eigen::Matrix3d::Identity();
    Eigen::Matrix<double, 3, 4> B = Eigen::Matrix<double, 3, 4>::Random(), X = B;
    symmetric_solve_in_place(S, X);
    CHECK_LE((S * X - B).cwiseAbs().maxCoeff(), 1e-12);
  }

  using Law = CompositeLaw<2, 11>;
  using Mat211 = Eigen::Matrix<double, 2, 11>;
  using Vec11 = Eigen::Matrix<double, 11, 1>;
  struct Case {
    const char* name;
    Law::Config c;
  };
  std::vector<Case> cases;
  Law::Config base;
  base.Gamma.setZero();
  {
    Eigen::Matrix<double, 5, 5> A = Eigen::Matrix<double, 5, 5>::Random();
    base.Gamma.topLeftCorner<5, 5>() = 0.05 * A * A.transpose() + 0.01 * Eigen::Matrix<double, 5, 5>::Identity();
  }
  base.Gamma.diagonal().tail<6>() << 8.0, 8.0, 0.0, 0.0, 2.0, 2.0;  // no gain on F_v (rows 7, 8), as in tuned
  base.prediction_gain = 100.0;
  base.gain_update = GainUpdate::bounded_forgetting;
  base.forgetting = 0.2;
  base.gain_bound = 1e3;
  base.box.enabled = true;
  base.box.lo = Vec11::Constant(-2.0);
  base.box.hi = Vec11::Constant(2.0);
  cases.push_back({"bounded forgetting, box, zero gain rows", base});
  Law::Config c = base;
  c.gain_update = GainUpdate::constant;
  cases.push_back({"constant gain", c});
  c = base;
  c.prediction_gain = 0.0;
  cases.push_back({"kappa = 0 (gradient)", c});
  c = base;
  c.modification.dead_zone = 0.05;
  c.modification.leakage = Leakage::sigma;
  c.modification.leakage_gain = 0.3;
  c.normalisation = 0.5;
  c.center = Vec11::Constant(0.1);
  cases.push_back({"dead zone, sigma leakage, normalised", c});
  c = base;
  c.Gamma.diagonal().tail<6>().setConstant(3.0);
  c.gain_bound = 40.0;  // forgetting switches off near the bound
  cases.push_back({"every row with gain, near the gain bound", c});
  for (const Case& k : cases) {
    Law now(k.c);
    rac_reference::CompositeLawV0<2, 11> ref(k.c);
    Vec11 Pn = Vec11::Zero(), Pr = Vec11::Zero();
    double worst = 0.0;
    bool bitwise = true;
    for (int t = 0; t < 3000; ++t) {
      const Mat211 W = 3.0 * Mat211::Random(), W_f = 3.0 * Mat211::Random();
      const Vec2 s = 0.2 * Vec2::Random(), y_f = 5.0 * Vec2::Random();
      const bool freeze = t % 97 == 13;
      const UpdateInfo a = now.update(Pn, W, s, W_f, y_f, 1e-3, freeze);
      const UpdateInfo b = ref.update(Pr, W, s, W_f, y_f, 1e-3, freeze);
      CHECK(a.projected == b.projected && a.frozen == b.frozen && a.dead == b.dead);
      bitwise &= Pn == Pr && now.gain() == ref.gain() && now.gram() == ref.gram() &&
                 now.prediction_error() == ref.prediction_error();
      auto rel = [](const auto& x, const auto& y) { return (x - y).cwiseAbs().maxCoeff() / (1.0 + y.cwiseAbs().maxCoeff()); };
      worst = std::max({worst, rel(Pn, Pr), rel(now.gain(), ref.gain()), rel(now.gram(), ref.gram()),
                        rel(now.prediction_error(), ref.prediction_error())});
    }
    std::printf("  composite update vs the update before issue 24, %s: %s (worst relative %.3g)\n", k.name,
                bitwise ? "bitwise" : "not bitwise", worst);
    CHECK_LE(worst, 1e-12);
    CHECK(now.gain().allFinite() && Pn.allFinite());
  }
}

int main() {
  test_two_link_regressors();
  test_filtered_identity();
  test_gradient_law();
  test_composite_law();
  test_composite_matches_reference();
  test_bounds();
  test_pseudo_inertia();
  test_consistent_identification();
  test_closed_loop();
  test_excitation();
  test_no_allocation();
  return rac_test::finish("test_adaptation");
}

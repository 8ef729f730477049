// tests/cpp/test_model.cpp: identities of the arm model (eqs. 39-47, docs/errata.md, A1-A7)
// on random states: regressors against inverse dynamics, M against the point-mass
// Lagrangian, Property 2 (Mdot - 2C skew), J and Jdot against finite differences,
// inverse kinematics round trips, trig_shift against trig, and the parameter vectors
// of Tables 1 and 2.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include <Eigen/LU>  // determinant(), inverse() of the 2x2 references

#include "check.hpp"
#include "rac/arm_parameters.hpp"
#include "rac/dynamics.hpp"
#include "rac/kinematics.hpp"
#include "rac/regressor.hpp"
#include "rac/unstructured.hpp"

using namespace rac;

namespace {

constexpr int kSamples = 2000;  // >= 1000 random states per parameter vector
constexpr double kPi = 3.14159265358979323846;

struct Rng {
  std::mt19937_64 g{20100501ull};  // fixed seed: the test is reproducible
  double uni(double a, double b) { return std::uniform_real_distribution<double>(a, b)(g); }
  Vec2 vec(double a, double b) { return Vec2(uni(a, b), uni(a, b)); }
  ArmParameters arm() {
    ArmParameters p;
    p.l1 = uni(0.2, 2.0);
    p.l2 = uni(0.2, 2.0);
    p.m1 = uni(0.1, 5.0);
    p.m2 = uni(0.1, 5.0);
    p.g = uni(0.0, 20.0);
    return p;
  }
};

// The arm from first principles (point masses at the link ends, docs/errata.md),
// independent of dynamics.hpp: M = sum m_i J_i^T J_i, U = g sum m_i y_i.
Mat2 mass_matrix_lagrange(const ArmParameters& p, const Vec2& q) {
  Mat2 J1;
  J1 << -p.l1 * std::sin(q[0]), 0.0, p.l1 * std::cos(q[0]), 0.0;
  const Mat2 J2 = jacobian(p.l1, p.l2, q);
  return p.m1 * J1.transpose() * J1 + p.m2 * J2.transpose() * J2;
}
double potential_lagrange(const ArmParameters& p, const Vec2& q) {
  const double y1 = p.l1 * std::sin(q[0]);
  const double y2 = forward_kinematics(p.l1, p.l2, q)[1];
  return p.g * (p.m1 * y1 + p.m2 * y2);
}

void test_theta_tables() {
  // Exact decimal products; tolerance 1e-12 covers the rounding of 0.9 * 0.9 etc.
  const Vec5 t1 = theta(table1_arm()), t2 = theta(table2_known_arm());
  const double e1[5] = {1.0, 1.0, 2.0, 9.8, 19.6};
  const double e2[5] = {0.405, 0.405, 1.134, 4.05, 11.34};
  for (int i = 0; i < 5; ++i) {
    CHECK_NEAR(t1[i], e1[i], 1e-12);
    CHECK_NEAR(t2[i], e2[i], 1e-12);
  }
  // docs/errata.md, A5: P_true = theta_true - theta_known.
  const double p[5] = {0.595, 0.595, 0.866, 5.75, 8.26};
  for (int i = 0; i < 5; ++i) CHECK_NEAR(t1[i] - t2[i], p[i], 1e-12);
}

// Regressors equal inverse dynamics; M symmetric positive definite; Property 2.
void test_dynamics_identities(const Vec5& th, Rng& rng, const char* label) {
  int bad_sl = 0, bad_y = 0, bad_y_sl = 0, bad_spd = 0, bad_skew = 0;
  double worst_skew = 0.0;
  for (int k = 0; k < kSamples; ++k) {
    const Vec2 q = rng.vec(-kPi, kPi), qd = rng.vec(-5, 5), v = rng.vec(-5, 5), a = rng.vec(-5, 5);
    const Trig t = trig(q);
    const Mat2 M = mass_matrix(th, t), C = coriolis_matrix(th, t, qd);
    const Vec2 G = gravity(th, t);
    const double scale = 1.0 + th.cwiseAbs().sum() * 100.0;  // bound on |M a + C v + G|
    // Tolerance 1e-13 relative to that bound: both sides are a few dozen flops.
    const Vec2 ref_sl = M * a + C * v + G;
    if ((regressor_slotine_li(t, qd, v, a) * th - ref_sl).cwiseAbs().maxCoeff() > 1e-13 * scale) ++bad_sl;
    const Vec2 ref_y = M * a + C * qd + G;  // a plays qdd
    if ((regressor(t, qd, a) * th - ref_y).cwiseAbs().maxCoeff() > 1e-13 * scale) ++bad_y;
    if ((regressor(t, qd, a) - regressor_slotine_li(t, qd, qd, a)).cwiseAbs().maxCoeff() > 1e-13 * 50.0) ++bad_y_sl;
    if ((inverse_dynamics(th, t, qd, v, a) - ref_sl).cwiseAbs().maxCoeff() > 1e-13 * scale) ++bad_sl;
    // SPD: exact symmetry, det > 0 and trace > 0 <=> both eigenvalues > 0 for a 2x2.
    const double det = M(0, 0) * M(1, 1) - M(0, 1) * M(1, 0);
    if (!(M(0, 1) == M(1, 0) && det > 0.0 && M.trace() > 0.0)) ++bad_spd;
    // Property 2: xi^T (Mdot - 2C) xi = 0, Mdot by central differences of M along qd
    // (h = 1e-6). Error: O(h^2 |qd|^3 |M|) truncation + O(eps |M| / h) roundoff,
    // i.e. ~1e-9 |M|; tolerance 1e-6 relative to |xi|^2 (|Mdot| + 2|C|) + |xi|^2.
    const double h = 1e-6;
    const Mat2 Mdot = (mass_matrix(th, trig(Vec2(q + h * qd))) - mass_matrix(th, trig(Vec2(q - h * qd)))) / (2 * h);
    const Vec2 xi = rng.vec(-5, 5);
    const double s = xi.dot((Mdot - 2.0 * C) * xi);
    const double ref = xi.squaredNorm() * (1.0 + Mdot.cwiseAbs().maxCoeff() + 2.0 * C.cwiseAbs().maxCoeff());
    worst_skew = std::max(worst_skew, std::abs(s) / ref);
    if (!(std::abs(s) <= 1e-6 * ref)) ++bad_skew;
  }
  std::printf("  %s: worst relative xi'(Mdot-2C)xi = %.3g\n", label, worst_skew);
  CHECK_EQ_INT(bad_sl, 0);
  CHECK_EQ_INT(bad_y, 0);
  CHECK_EQ_INT(bad_y_sl, 0);
  CHECK_EQ_INT(bad_spd, 0);
  CHECK_EQ_INT(bad_skew, 0);
}

// theta(p), M, C and G against the point-mass Lagrangian (independent of the header's
// algebra; this is what catches errors 1-4 of the print). Finite differences with
// h = 1e-5 (Mdot, dU/dq, d(qd' M qd)/dq): truncation ~1e-10 |M| |qd|^3, roundoff
// ~1e-11 |M|; tolerance 1e-6 relative to the magnitude of the torques.
void test_against_lagrangian(Rng& rng) {
  int bad_M = 0, bad_G = 0, bad_C = 0;
  for (int k = 0; k < kSamples; ++k) {
    const ArmParameters p = rng.arm();
    const Vec5 th = theta(p);
    const Vec2 q = rng.vec(-kPi, kPi), qd = rng.vec(-5, 5);
    const Trig t = trig(q);
    const Mat2 Mref = mass_matrix_lagrange(p, q);
    const double sM = 1.0 + Mref.cwiseAbs().maxCoeff();
    if ((mass_matrix(th, t) - Mref).cwiseAbs().maxCoeff() > 1e-12 * sM) ++bad_M;

    const double h = 1e-5;
    Vec2 Gref, dKE;
    for (int i = 0; i < 2; ++i) {
      Vec2 dq = Vec2::Zero();
      dq[i] = h;
      Gref[i] = (potential_lagrange(p, q + dq) - potential_lagrange(p, q - dq)) / (2 * h);
      dKE[i] = (qd.dot(mass_matrix_lagrange(p, q + dq) * qd) - qd.dot(mass_matrix_lagrange(p, q - dq) * qd)) / (2 * h);
    }
    const double sG = 1.0 + p.g * (p.m1 + p.m2) * (p.l1 + p.l2);
    if ((gravity(th, t) - Gref).cwiseAbs().maxCoeff() > 1e-6 * sG) ++bad_G;
    // Euler-Lagrange: C qd = Mdot qd - 1/2 d/dq (qd' M qd).
    const Mat2 Mdot = (mass_matrix_lagrange(p, q + h * qd) - mass_matrix_lagrange(p, q - h * qd)) / (2 * h);
    const Vec2 hvec = Mdot * qd - 0.5 * dKE;
    if ((coriolis_matrix(th, t, qd) * qd - hvec).cwiseAbs().maxCoeff() > 1e-6 * sM * 25.0) ++bad_C;
  }
  CHECK_EQ_INT(bad_M, 0);
  CHECK_EQ_INT(bad_G, 0);
  CHECK_EQ_INT(bad_C, 0);
}

// J against central differences of forward_kinematics; Jdot against central
// differences of J along q(t) = q0 + qd t; det J = l1 l2 s2.
void test_kinematics(Rng& rng) {
  int bad_J = 0, bad_Jd = 0, bad_det = 0;
  double worst_J = 0.0, worst_Jd = 0.0;
  for (int k = 0; k < kSamples; ++k) {
    const double l1 = rng.uni(0.2, 2.0), l2 = rng.uni(0.2, 2.0);
    const Vec2 q = rng.vec(-kPi, kPi), qd = rng.vec(-5, 5);
    const Trig t = trig(q);
    const double h = 1e-6;
    // J: truncation h^2 (l1 + l2) / 6 ~ 1e-12, roundoff eps (l1 + l2) / h ~ 1e-9; tol 1e-8.
    Mat2 Jfd;
    for (int i = 0; i < 2; ++i) {
      Vec2 dq = Vec2::Zero();
      dq[i] = h;
      Jfd.col(i) = (forward_kinematics(l1, l2, Vec2(q + dq)) - forward_kinematics(l1, l2, Vec2(q - dq))) / (2 * h);
    }
    const double eJ = (jacobian(l1, l2, t) - Jfd).cwiseAbs().maxCoeff();
    worst_J = std::max(worst_J, eJ);
    if (!(eJ <= 1e-8)) ++bad_J;
    // Jdot: truncation h^2 |qd|^3 (l1 + l2) ~ 5e-10, roundoff eps |J| |qd| / h ~ 1e-8; tol 1e-7.
    const Mat2 Jdfd = (jacobian(l1, l2, Vec2(q + h * qd)) - jacobian(l1, l2, Vec2(q - h * qd))) / (2 * h);
    const double eJd = (jacobian_dot(l1, l2, t, qd) - Jdfd).cwiseAbs().maxCoeff();
    worst_Jd = std::max(worst_Jd, eJd);
    if (!(eJd <= 1e-7)) ++bad_Jd;
    if (!(std::abs(jacobian(l1, l2, t).determinant() - jacobian_det(l1, l2, t)) <= 1e-14 * (1 + l1 * l2) * 4)) ++bad_det;
  }
  std::printf("  worst |J - J_fd| = %.3g, worst |Jdot - Jdot_fd| = %.3g\n", worst_J, worst_Jd);
  CHECK_EQ_INT(bad_J, 0);
  CHECK_EQ_INT(bad_Jd, 0);
  CHECK_EQ_INT(bad_det, 0);
}

// inverse_kinematics(forward_kinematics(q)) = q for q2 in (0, pi) (elbow up) and in
// (-pi, 0) (elbow down), q1 modulo 2 pi. q2 kept 0.05 rad away from 0 and pi where
// acos amplifies rounding by 1/sin(q2) <= 20: tolerance 1e-9 rad and 1e-12 m.
void test_inverse_kinematics(Rng& rng) {
  int bad_q = 0, bad_X = 0, bad_unreach = 0;
  for (int k = 0; k < kSamples; ++k) {
    const double l1 = rng.uni(0.2, 2.0), l2 = rng.uni(0.2, 2.0);
    const bool up = (k % 2) == 0;
    const double q2 = (up ? 1.0 : -1.0) * rng.uni(0.05, kPi - 0.05);
    const Vec2 q(rng.uni(-kPi, kPi), q2);
    const Vec2 X = forward_kinematics(l1, l2, q);
    Vec2 qs(123.0, 456.0);
    if (!inverse_kinematics(l1, l2, X, qs, up)) {
      ++bad_q;
      continue;
    }
    const double d1 = std::remainder(qs[0] - q[0], 2 * kPi);
    if (!(std::abs(d1) <= 1e-9 && std::abs(qs[1] - q[1]) <= 1e-9)) ++bad_q;
    if (!((forward_kinematics(l1, l2, qs) - X).cwiseAbs().maxCoeff() <= 1e-12 * (1 + l1 + l2))) ++bad_X;
    // Out of reach (beyond l1 + l2, or inside |l1 - l2|): false and q untouched.
    const Vec2 far = X.normalized() * (l1 + l2) * 1.01;
    Vec2 keep(7.0, 8.0);
    if (inverse_kinematics(l1, l2, far, keep, up) || keep != Vec2(7.0, 8.0)) ++bad_unreach;
    if (std::abs(l1 - l2) > 0.05) {
      const Vec2 near = X.normalized() * std::abs(l1 - l2) * 0.9;
      if (inverse_kinematics(l1, l2, near, keep, up) || keep != Vec2(7.0, 8.0)) ++bad_unreach;
    }
  }
  CHECK_EQ_INT(bad_q, 0);
  CHECK_EQ_INT(bad_X, 0);
  CHECK_EQ_INT(bad_unreach, 0);
}

// The paper's initial error (docs/errata.md, A7 and C10): e(0) = (45, 26) mm at rest, q2 > 0.
// trig_shift(q0, trig(q0), dq) for |dq| <= 1/8 (the series): sin, cos of the exact sum
// q0 + dq within 4 eps (reference in long double). Beyond: exactly trig(q0 + dq), the
// fallback. NaN in -> NaN out.
void test_trig_shift(Rng& rng) {
  double worst = 0.0;
  int bad = 0, bad_fallback = 0;
  for (int k = 0; k < 20 * kSamples; ++k) {
    const Vec2 q0 = rng.vec(-20, 20);
    if (k % 4 == 0) {  // beyond the series' range
      Vec2 dq = rng.vec(-0.5, 0.5);
      dq[k % 8 == 0 ? 0 : 1] = 0.2;
      const Trig a = trig_shift(q0, trig(q0), dq), b = trig(Vec2(q0 + dq));
      if (!(a.s1 == b.s1 && a.c1 == b.c1 && a.s2 == b.s2 && a.c2 == b.c2 && a.s12 == b.s12 && a.c12 == b.c12))
        ++bad_fallback;
      continue;
    }
    const Vec2 dq = rng.vec(-0.125, 0.125);
    const long double a1 = static_cast<long double>(q0[0]) + dq[0], a2 = static_cast<long double>(q0[1]) + dq[1];
    const Trig a = trig_shift(q0, trig(q0), dq);
    const double e = static_cast<double>(std::max({std::fabs(a.s1 - std::sin(a1)), std::fabs(a.c1 - std::cos(a1)),
                                                   std::fabs(a.s2 - std::sin(a2)), std::fabs(a.c2 - std::cos(a2)),
                                                   std::fabs(a.s12 - std::sin(a1 + a2)),
                                                   std::fabs(a.c12 - std::cos(a1 + a2))}));
    worst = std::max(worst, e);
    if (!(e <= 4 * 2.220446049250313e-16)) ++bad;
  }
  std::printf("  worst |trig_shift - sin, cos (long double)| = %.3g for |dq| <= 1/8\n", worst);
  CHECK_EQ_INT(bad, 0);
  CHECK_EQ_INT(bad_fallback, 0);
  const Trig n = trig_shift(Vec2(0.3, 0.4), trig(Vec2(0.3, 0.4)), Vec2(std::nan(""), 0.0));
  CHECK(std::isnan(n.s1) && std::isnan(n.c12));
}

// all_finite (rac/types.hpp, the guard of every real-time output): the branch-free sum of
// 0 * x_i against std::isfinite entry by entry, for NaN, +-Inf and extreme finite values
// (DBL_MAX, the smallest subnormal, -0) at every position of fixed and dynamic vectors
// and matrices of sizes 0 to 9.
void test_all_finite(Rng& rng) {
  const double specials[] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                             -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::max(),
                             -std::numeric_limits<double>::max(), std::numeric_limits<double>::denorm_min(),
                             -0.0, 1e300};
  auto reference = [](const Eigen::MatrixXd& v) {
    for (Eigen::Index i = 0; i < v.size(); ++i)
      if (!std::isfinite(v.data()[i])) return false;
    return true;
  };
  int cases = 0;
  for (int n = 0; n <= 9; ++n) {
    for (int pos = 0; pos < std::max(n, 1); ++pos) {
      for (double x : specials) {
        Eigen::VectorXd v(n);
        for (int i = 0; i < n; ++i) v[i] = rng.uni(-1e3, 1e3);
        if (n > 0) v[pos] = x;
        CHECK(all_finite(v) == reference(v));
        Eigen::MatrixXd m = Eigen::MatrixXd::Constant(n, 3, 0.5);
        if (n > 0) m(pos, 1) = x;
        CHECK(all_finite(m) == reference(m));
        CHECK(all_finite(m.col(1)) == reference(Eigen::MatrixXd(m.col(1))));
        cases += 3;
      }
    }
  }
  Vec5 p = Vec5::Constant(std::numeric_limits<double>::max());
  CHECK(all_finite(p));  // 0 * DBL_MAX = 0: the sum never overflows
  p[4] = std::numeric_limits<double>::infinity();
  CHECK(!all_finite(p));
  Vec2 t(1.0, -std::numeric_limits<double>::quiet_NaN());
  CHECK(!all_finite(t));
  CHECK(all_finite(Vec2(-0.0, 0.0)));
  CHECK(cases > 500);
}


}  // namespace

int main() {
  Rng rng;
  test_theta_tables();
  test_dynamics_identities(theta(table1_arm()), rng, "theta_true (Table 1)");
  test_dynamics_identities(theta(table2_known_arm()), rng, "theta_known (Table 2)");
  for (int r = 0; r < 5; ++r) test_dynamics_identities(theta(rng.arm()), rng, "random positive parameters");
  test_against_lagrangian(rng);
  test_kinematics(rng);
  test_inverse_kinematics(rng);
  test_trig_shift(rng);
  test_all_finite(rng);
  return rac_test::finish("test_model");
}

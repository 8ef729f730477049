// tests/cpp/test_simulation.cpp: closed-loop outcomes (docs/errata.md, C10 set-up).
// Determinism, the paper scenario (bounded, but slower than the paper claims), the
// printed acceleration regressor (diverges), the tuned scenario (meets the claim).
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "check.hpp"
#include "rac/rac.hpp"

using namespace rac;

namespace {

template <typename T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

bool same_log(const SimulationLog& a, const SimulationLog& b) {
  return a.n == b.n && a.diverged == b.diverged && a.reason == b.reason && a.status_union == b.status_union &&
         same_bytes(a.t, b.t) && same_bytes(a.q, b.q) && same_bytes(a.qd, b.qd) && same_bytes(a.X, b.X) &&
         same_bytes(a.Xd, b.Xd) && same_bytes(a.e, b.e) && same_bytes(a.tau, b.tau) && same_bytes(a.P_hat, b.P_hat) &&
         same_bytes(a.V, b.V) && same_bytes(a.status, b.status) &&
         std::memcmp(&a.divergence_time, &b.divergence_time, sizeof(double)) == 0;
}

double err_norm(const SimulationLog& L, std::size_t i) { return std::hypot(L.e[2 * i], L.e[2 * i + 1]); }

// Max |e| [m] over logged rows with t in [t0, t1].
double max_err(const SimulationLog& L, double t0, double t1) {
  double m = 0.0;
  for (std::size_t i = 0; i < L.n; ++i)
    if (L.t[i] >= t0 && L.t[i] <= t1) m = std::max(m, err_norm(L, i));
  return m;
}
double min_err(const SimulationLog& L, double t0, double t1) {
  double m = 1e300;
  for (std::size_t i = 0; i < L.n; ++i)
    if (L.t[i] >= t0 && L.t[i] <= t1) m = std::min(m, err_norm(L, i));
  return m;
}
double max_abs(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

// Every logged signal finite over the n rows written (V only on non-fault rows, where
// it is defined; it is NaN by contract on fault rows), and the sizes match n.
bool log_finite(const SimulationLog& L) {
  const std::size_t n = L.n;
  if (L.t.size() != n || L.q.size() != 2 * n || L.P_hat.size() != 5 * n || L.status.size() != n) return false;
  auto fin = [](const std::vector<double>& v) {
    for (double x : v)
      if (!std::isfinite(x)) return false;
    return true;
  };
  if (!(fin(L.t) && fin(L.q) && fin(L.qd) && fin(L.X) && fin(L.Xd) && fin(L.e) && fin(L.tau) && fin(L.P_hat)))
    return false;
  for (std::size_t i = 0; i < n; ++i)
    if (!status::is_fault(L.status[i]) && !std::isfinite(L.V[i])) return false;
  return true;
}

void test_determinism() {
  const SimulationLog a = simulate(paper_scenario()), b = simulate(paper_scenario());
  CHECK(a.n == 10001);
  CHECK(same_log(a, b));
  Scenario noisy = paper_scenario();
  noisy.sensor.x_noise_std = 1e-4;
  noisy.sensor.seed = 7;
  const SimulationLog n1 = simulate(noisy), n2 = simulate(noisy);
  CHECK(same_log(n1, n2));
  CHECK(!same_log(n1, a));  // the noise acts
  noisy.sensor.seed = 8;
  const SimulationLog n3 = simulate(noisy);
  CHECK(!same_log(n1, n3));
  CHECK(!same_bytes(n1.tau, n3.tau));
  // Re-running one Simulation object reproduces simulate() (run() resets everything).
  Simulation s(paper_scenario());
  s.run();
  const SimulationLog& r = s.run();
  CHECK(r.n == a.n && std::memcmp(r.tau.data(), a.tau.data(), a.tau.size() * sizeof(double)) == 0);
}

// Table 2 gains with the corrected equations and the Slotine-Li regressor.
void test_paper() {
  const SimulationLog L = simulate(paper_scenario());
  const double emax = max_err(L, 0.0, 10.0), e12 = min_err(L, 1.0, 2.0), e1 = max_err(L, 0.999, 1.001),
               eend = max_err(L, 9.0, 10.0), taumax = max_abs(L.tau);
  std::printf("  paper: max|e| = %.4f m, |e(1 s)| = %.4f m, min|e| on [1,2] s = %.4f m, max|e| on [9,10] s = %.4g m, "
              "max|tau| = %.1f N m\n",
              emax, e1, e12, eend, taumax);
  CHECK(!L.diverged);
  CHECK(L.reason == Divergence::none);
  CHECK(L.n == 10001);
  CHECK(log_finite(L));
  CHECK(!(L.status_union & status::kFaultMask));
  // Bounded: max |e| over 10 s measured 57.8 mm (|e(0)| = |(45, 26)| mm = 52.0 mm);
  // asserted < 0.1 m and within [52, 65] mm.
  CHECK_LT(emax, 0.1);
  CHECK_LE(std::hypot(0.045, 0.026), emax);
  CHECK_LT(emax, 0.065);
  // The paper claims errors below 1 mm within 1 s. With alpha = 0.4 1/s, on the sliding
  // surface Z_x = 0 the error obeys edot = -alpha e: exp(-0.4) = 67 % of e(0) is left
  // after 1 s (docs/errata.md, C8). Measured: 36 mm at 1 s, >= 34 mm on [1, 2] s.
  CHECK_LT(1e-3, e12);
  CHECK_LT(0.5 * std::exp(-0.4) * std::hypot(0.045, 0.026), e1);  // at least half the sliding-surface value
  // Nor later: with P_hat(0) = 0 and Gamma = I the gravity mismatch (P4, P5 = 5.75,
  // 8.26) adapts slowly, and the discontinuous u_r sampled at 1 kHz chatters with a
  // biased mean Z_q, so e plateaus at a few cm (measured 54 mm on [9, 10] s; at 10 kHz
  // it falls to 6.5 mm on [5, 10] s, see test_sampling_rate).
  CHECK_LT(1e-3, eend);
}

// The plateau of the paper scenario is a sampling effect of u_r: the same scenario
// controlled at 10 kHz converges (measured max |e| on [5, 10] s: 6.5 mm; asserted < 20 mm,
// against 57.8 mm at 1 kHz).
void test_sampling_rate() {
  Scenario sc = paper_scenario();
  sc.controller.dt = 1e-4;
  const SimulationLog L = simulate(sc);
  const double e5 = max_err(L, 5.0, 10.0);
  std::printf("  paper at 10 kHz: max|e| on [5,10] s = %.4g m\n", e5);
  CHECK(!L.diverged);
  CHECK_LT(e5, 0.02);
}

// The sliding surface (eqs. 11-12): with the exact model (known = Table 1), no friction
// or disturbance and the computed-torque law, Z_q decays with K / M (~50 1/s) and then
// e follows edot = -alpha e: |e(t)| / (|e(0)| exp(-alpha t)) stays in [0.85, 1.05] for
// t = 1..10 s (measured 0.93-0.98: the Z_q transient of the first ~0.1 s costs ~2 %,
// the rest is the 1 kHz zero-order hold).
void test_sliding_surface() {
  Scenario sc = paper_scenario();
  sc.terms = UnstructuredTerms::none();
  sc.controller.known = table1_arm();
  sc.controller.law = Law::computed_torque;
  const SimulationLog L = simulate(sc);
  const double e0 = err_norm(L, 0);
  for (int T = 1; T <= 10; ++T) {
    const std::size_t i = static_cast<std::size_t>(T) * 1000;
    const double ratio = err_norm(L, i) / (e0 * std::exp(-sc.controller.alpha * T));
    CHECK_MSG(ratio >= 0.85 && ratio <= 1.05, "t = %g s: ratio %.4g", double(T), ratio);
  }
}

// The printed acceleration regressor (eq. 26 with qdd by backward difference):
// u_a = Y(q, qd, qdd_hat) P_hat makes tau depend on qdd through the previous sample,
// an algebraic loop (tau -> qdd -> qdd_hat -> tau) whose gain grows with P_hat; the
// adaptive law feeds it, the loop drifts and the arm is driven past the speed bound.
void test_paper_literal() {
  const SimulationLog L = simulate(paper_literal_scenario());
  std::printf("  paper_literal: diverged = %d (%s) at t = %.3f s, n = %zu rows\n", int(L.diverged),
              divergence_name(L.reason), L.divergence_time, L.n);
  CHECK(L.diverged);
  CHECK(L.reason != Divergence::none);
  CHECK(std::isfinite(L.divergence_time));
  // Measured 0.606 s (joint speed beyond 100 rad/s); asserted in [0.5, 0.75] s to allow
  // for floating-point differences across compilers (the blow-up is fast).
  CHECK_LT(0.5, L.divergence_time);
  CHECK_LT(L.divergence_time, 0.75);
  CHECK(log_finite(L));
  CHECK(L.n >= 1 && L.n <= 1001);
  CHECK_NEAR(L.t[L.n - 1] + L.dt, L.divergence_time, 1e-9);
}

// rac's tuned configuration (alpha 75, boundary layer, composite adaptation with bounds
// from priors, |tau| <= 35 N m; re-derived in issue 11, docs/adaptation.md) meets the
// paper's claim: measured max |e| on [1, 10] s = 0.13 mm, chattering 0.006 N m per
// sample. Asserted: < 1 mm after 1 s, < 0.5 N m per sample.
void test_tuned() {
  const SimulationLog L = simulate(tuned_scenario());
  const double e_after = max_err(L, 1.0, 10.0), e5 = max_err(L, 5.0, 10.0), taumax = max_abs(L.tau);
  double chat = 0.0;
  std::size_t nchat = 0;
  for (std::size_t i = 1; i < L.n; ++i)
    if (L.t[i] >= 0.1) {
      chat += std::abs(L.tau[2 * i] - L.tau[2 * i - 2]) + std::abs(L.tau[2 * i + 1] - L.tau[2 * i - 1]);
      ++nchat;
    }
  chat /= 2.0 * static_cast<double>(nchat);  // mean over both joints
  std::printf("  tuned: max|e| on [1,10] s = %.4g m, on [5,10] s = %.4g m, max|tau| = %.2f N m, chattering %.4g N m\n",
              e_after, e5, taumax, chat);
  CHECK(!L.diverged);
  CHECK(log_finite(L));
  CHECK_LT(e_after, 1e-3);
  CHECK_LT(e5, 1e-3);
  CHECK_LE(taumax, 35.0);
  CHECK_LT(chat, 0.5);
  CHECK((L.status_union & status::kFaultMask) == 0u);
}

// Without friction and disturbance, eq. (28) is a Lyapunov function of the corrected
// closed loop: V(10 s) is far below V(0), and V never rises above V(0) by more than the
// sampling effects of the 1 kHz discontinuous u_r (tolerance 1 % of V(0)).
void test_lyapunov() {
  Scenario sc = paper_scenario();
  sc.terms = UnstructuredTerms::none();
  const SimulationLog L = simulate(sc);
  double vmax = 0.0;
  for (std::size_t i = 0; i < L.n; ++i) vmax = std::max(vmax, L.V[i]);
  std::printf("  lyapunov (no dA): V(0) = %.4g, max V = %.4g, V(10 s) = %.4g\n", L.V[0], vmax, L.V[L.n - 1]);
  CHECK(L.V[0] > 0.0);
  CHECK_LE(vmax, 1.01 * L.V[0]);
  CHECK_LT(L.V[L.n - 1], L.V[0]);
}


// rac/sensor.hpp: the one random source, the velocity low-pass and its derived cut-off.
void test_sensor_pieces() {
  // Gaussian: reproducible from its seed, reseedable, mean 0 and variance 1 to 1 %
  Gaussian a(42), b(42);
  double s = 0.0, s2 = 0.0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = a();
    CHECK(x == b());
    s += x;
    s2 += x * x;
  }
  CHECK_LT(std::abs(s / n), 0.01);
  CHECK_LT(std::abs(s2 / n - 1.0), 0.01);
  a.seed(42);
  Gaussian c(42);
  CHECK(a() == c());
  // the low-pass: a step of 1 reaches 1 - (1 - a)^k after k samples, a = 1 - exp(-2 pi f dt)
  VelocityFilter<Vec2> f(50.0, 1e-3);
  const double al = 1.0 - std::exp(-2.0 * M_PI * 50.0 * 1e-3);
  Vec2 v(0.0, 0.0);
  f.apply(v);  // starts from the first sample
  for (int k = 1; k <= 10; ++k) {
    v = Vec2(1.0, -2.0);
    f.apply(v);
    CHECK_NEAR(v[0], 1.0 - std::pow(1.0 - al, k), 1e-14);
    CHECK_NEAR(v[1], -2.0 * (1.0 - std::pow(1.0 - al, k)), 1e-14);
  }
  Vec2 bad(NAN, 0.0);
  f.apply(bad);  // a fault passes as it is and leaves the state alone
  CHECK(std::isnan(bad[0]));
  v = Vec2(1.0, -2.0);
  f.apply(v);
  CHECK_NEAR(v[0], 1.0 - std::pow(1.0 - al, 11), 1e-14);
  // the derived cut-off: 0 without noise, within [1.5, 5] kappa / (2 pi), falling with the noise
  CHECK(derived_velocity_cutoff(0.0, 1e-3, 100.0, 1e-4) == 0.0);
  const double f1 = derived_velocity_cutoff(1e-4, 1e-3, 100.0, 1e-4), f2 = derived_velocity_cutoff(1e-3, 1e-3, 100.0, 1e-4);
  CHECK_NEAR(f1, 500.0 / (2.0 * M_PI), 1e-9);
  CHECK_LT(f2, f1);
  CHECK(f2 >= 150.0 / (2.0 * M_PI) - 1e-9);
  // the velocity noise of a differentiated encoder: sqrt(2 (s_q^2 + r^2 / 12)) / dt
  JointSensor js;
  js.velocity = VelocitySource::difference;
  js.q_noise_std = 1e-5;
  CHECK_NEAR(velocity_noise_std(js, 1e-3), std::sqrt(2.0) * 1e-2, 1e-15);
  js.q_noise_std = -1.0;
  CHECK_THROWS_WITH(js.validate("S"), "S.q_noise_std");
}

/// The paper scenario starts 0.045 m, 0.026 m off the path, elbow up, at rest (moved here
/// from test_model.cpp, which no longer includes the closed loop).
void test_initial_state() {
  const Scenario sc = paper_scenario();
  const Vec2 X0 = forward_kinematics(1.0, 1.0, sc.initial.q);
  const Vec2 e0 = sc.path(0.0).Xd - X0;
  CHECK_NEAR(e0[0], 0.045, 1e-12);
  CHECK_NEAR(e0[1], 0.026, 1e-12);
  CHECK(sc.initial.q[1] > 0.0);
  CHECK(sc.initial.qd == Vec2::Zero());
}

}  // namespace

int main() {
  test_initial_state();
  test_determinism();
  test_paper();
  test_paper_literal();
  test_sampling_rate();
  test_sliding_surface();
  test_tuned();
  test_lyapunov();
  test_sensor_pieces();
  return rac_test::finish("test_simulation");
}

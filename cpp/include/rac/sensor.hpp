// rac/sensor.hpp: what the controller of a closed loop sees of its plant, for every
// arm (the two-link loop rac/simulation.hpp and the chain loop
// rac/task/chain_simulation.hpp), and the estimators a robot puts between its sensors
// and its controller.
//
// The sensor, sample k at t_k (the plant's true q, qd and tip position x):
//   q_m   = Q(q) + n_q,     Q(v) = r round(v / r) (encoder resolution r; none if r = 0)
//   qd_m  = qd + n_qd                          (velocity = measured: a velocity sensor)
//         = (q_m[k] - q_m[k-1]) / dt           (velocity = difference: the drive
//                                               differentiates its encoder; 0 at k = 0)
//   x_m   = x + n_x                            (a tip-position sensor: x_noise_std > 0)
//   n_q ~ N(0, q_noise_std^2), n_qd ~ N(0, qd_noise_std^2), n_x ~ N(0, x_noise_std^2),
//   independent per joint and axis, drawn from one splitmix64 + Box-Muller source
//   (Gaussian below: the same numbers on every platform and standard library) in the
//   order q (per joint), qd (per joint), x (per axis), each only when its std is > 0.
//   Dropout: in [dropout_start, dropout_start + dropout_duration) x_m is NaN, and with
//   dropout_joints q_m and qd_m too. Delay: the controller reads the sample of
//   k - delay_samples (the first sample before that).
//
// The estimators (after the delay, on the controller's side; JointEstimator below):
//   qd_f[k] = qd_f[k-1] + a (qd_m - qd_f[k-1]),  a = 1 - exp(-2 pi f_c dt)
//   (velocity_cutoff f_c [Hz]; 0: none), from the first sample (no start-up transient);
//   a non-finite sample passes through as it is and leaves the filter's state alone.
//   q_f[k]  = p + b (q_m - p),  p = q_f[k-1] + dt qd_f[k]   (a complementary filter on
//   the joint position: the fast part from the velocity, the slow part from the encoder;
//   no lag on a consistent signal), b = 1 - exp(-w_c dt) (position_crossover w_c
//   [rad/s]; 0: none).
//   The tip position (chain loop): x_f = FK(q_m) + r_f, r_f the low-pass (time constant
//   x_time_constant T [s]; 0: x_f = x_m) of the residual x_m - FK(q_m): the fast part
//   from the encoders through the controller's kinematics, only the slow part from the
//   tip sensor (a complementary filter: far less lag than a low-pass on x_m).
//
//   Or, in place of the two joint filters (estimator = observer), the model-based joint
//   observer of rac/chain/joint_observer.hpp: a steady-state Kalman filter per joint on
//   the nominal model, with the state [q, qd, d] (d the acceleration the nominal model
//   misses). Its gain (observer_gain below) follows from the stated noise and a
//   process intensity w [rad^2/s^5] per joint of d, a random walk: F = [1 dt dt^2/2; 0 1 dt; 0 0 1],
//   H = [1 0 0; 0 1 0] (velocity measured; [1 0 0] for velocity = difference, whose
//   velocity adds nothing to the position it is made of), R = diag(s_q^2, s_v^2),
//   Q = diag(0, 0, w dt); P = (I - L H)(F P F^T + Q), L = (F P F^T + Q) H^T (H (.) H^T +
//   R)^-1 iterated to its fixed point.
//
// Defaults (NaN: derived from the stated noise at the loop's construction;
// derived_velocity_cutoff, derived_position_crossover, derived_x_time_constant,
// derived_observer_intensity): see their comments; a field set by the user is used as it
// is. estimator = automatic takes the observer where the joint velocity is noisy and the
// user set neither joint filter, the filters otherwise. A noiseless sensor derives no
// filter and no observer: its run is bitwise the unfiltered one.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

namespace rac {

/// Deterministic Gaussian source (splitmix64 + Box-Muller), the same on every platform.
class Gaussian {
 public:
  explicit Gaussian(std::uint64_t seed = 1) noexcept : s_(seed) {}
  void seed(std::uint64_t s) noexcept {
    s_ = s;
    have_ = false;
  }
  double operator()() noexcept {
    if (have_) {
      have_ = false;
      return spare_;
    }
    const double u1 = (static_cast<double>(next() >> 11) + 0.5) * 0x1.0p-53;
    const double u2 = static_cast<double>(next() >> 11) * 0x1.0p-53;
    const double r = std::sqrt(-2.0 * std::log(u1)), a = 6.283185307179586 * u2;
    spare_ = r * std::sin(a);
    have_ = true;
    return r * std::cos(a);
  }

 private:
  std::uint64_t next() noexcept {
    std::uint64_t z = (s_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  std::uint64_t s_;
  double spare_ = 0.0;
  bool have_ = false;
};

/// Where the controller's joint velocity comes from (header comment).
enum class VelocitySource : int { measured = 0, difference = 1 };

/// What estimates the joint state from the joint sensor (header comment).
enum class JointEstimator : int { automatic = 0, filter = 1, observer = 2 };

/// The joint side of a sensor and its estimators (header comment); the chain loop's
/// whole sensor (with a tip-position sensor and the dropout), the two-link loop's joint
/// side (rac/simulation.hpp SensorModel holds it beside its task-space filter).
struct JointSensor {
  double q_noise_std = 0.0;         ///< [rad] (or m for a prismatic joint)
  double qd_noise_std = 0.0;        ///< [rad/s], with velocity = measured
  double encoder_resolution = 0.0;  ///< quantisation step of q [rad]; 0 = none
  VelocitySource velocity = VelocitySource::measured;
  /// Cut-off of the first-order low-pass on the joint velocity [Hz]; 0: none; NaN:
  /// derived from the stated noise (derived_velocity_cutoff).
  double velocity_cutoff = std::numeric_limits<double>::quiet_NaN();
  /// Crossover of the complementary joint-position filter [rad/s]; 0: none; NaN:
  /// derived (derived_position_crossover).
  double position_crossover = std::numeric_limits<double>::quiet_NaN();
  /// automatic: the observer for a noisy joint velocity with neither filter set, else
  /// the filters; filter: velocity_cutoff and position_crossover; observer: the
  /// model-based joint observer (rac/chain/joint_observer.hpp).
  JointEstimator estimator = JointEstimator::automatic;
  /// Process intensity w of the observer's disturbance state [rad^2/s^5], every joint;
  /// NaN: derived per joint (derived_observer_intensity).
  double observer_intensity = std::numeric_limits<double>::quiet_NaN();
  double x_noise_std = 0.0;         ///< tip-position sensor noise per axis [m]; 0: no tip sensor
  /// Time constant of the complementary tip filter [s]; 0: none; NaN: derived.
  double x_time_constant = std::numeric_limits<double>::quiet_NaN();
  int delay_samples = 0;            ///< [controller periods]
  std::uint64_t seed = 1;           ///< of the noise (runs are reproducible)
  double dropout_start = 0.0;       ///< [s]
  double dropout_duration = 0.0;    ///< [s]; 0 = no dropout
  bool dropout_joints = false;      ///< the joint measurements drop out as well

  bool dropout_at(double t) const noexcept {
    return dropout_duration > 0.0 && t >= dropout_start && t < dropout_start + dropout_duration;
  }
  bool noisy_joints() const noexcept {
    return q_noise_std > 0.0 || encoder_resolution > 0.0 || velocity == VelocitySource::difference ||
           (velocity == VelocitySource::measured && qd_noise_std > 0.0);
  }

  /// Throws std::invalid_argument naming `where`.field.
  void validate(const std::string& where) const {
    auto need = [&](bool ok, const char* f, const char* rule) {
      if (!ok) throw std::invalid_argument(where + "." + f + " " + rule);
    };
    auto nonneg = [&](double v, const char* f) { need(std::isfinite(v) && v >= 0.0, f, "must be finite and >= 0"); };
    nonneg(q_noise_std, "q_noise_std");
    nonneg(qd_noise_std, "qd_noise_std");
    nonneg(encoder_resolution, "encoder_resolution");
    nonneg(x_noise_std, "x_noise_std");
    need(velocity == VelocitySource::measured || velocity == VelocitySource::difference, "velocity",
         "must be measured or difference");
    need(std::isnan(velocity_cutoff) || (std::isfinite(velocity_cutoff) && velocity_cutoff >= 0.0), "velocity_cutoff",
         "must be finite and >= 0 Hz (0: no filter), or NaN (derived from the noise)");
    need(std::isnan(position_crossover) || (std::isfinite(position_crossover) && position_crossover >= 0.0),
         "position_crossover", "must be finite and >= 0 rad/s (0: no filter), or NaN (derived from the noise)");
    const int e = static_cast<int>(estimator);
    need(e >= 0 && e <= 2, "estimator", "must be automatic, filter or observer");
    need(std::isnan(observer_intensity) || (std::isfinite(observer_intensity) && observer_intensity > 0.0),
         "observer_intensity", "must be finite and > 0 rad^2/s^5, or NaN (derived from the noise)");
    need(std::isnan(x_time_constant) || (std::isfinite(x_time_constant) && x_time_constant >= 0.0), "x_time_constant",
         "must be finite and >= 0 s (0: no filter), or NaN (derived from the noise)");
    need(delay_samples >= 0 && delay_samples <= 10000, "delay_samples", "must be in [0, 10000]");
    need(std::isfinite(dropout_start) && dropout_start >= 0.0, "dropout_start", "must be finite and >= 0");
    need(std::isfinite(dropout_duration) && dropout_duration >= 0.0, "dropout_duration", "must be finite and >= 0");
  }
};

/// Standard deviation of the measured joint position [rad]: the noise and the
/// quantisation (uniform, r^2 / 12).
inline double position_noise_std(const JointSensor& s) noexcept {
  return std::sqrt(s.q_noise_std * s.q_noise_std + s.encoder_resolution * s.encoder_resolution / 12.0);
}

/// Standard deviation of the joint velocity the estimator receives [rad/s]: the
/// velocity sensor's, or for velocity = difference the difference of two position
/// samples, sqrt(2) s_q / dt.
inline double velocity_noise_std(const JointSensor& s, double dt) noexcept {
  if (s.velocity == VelocitySource::measured) return s.qd_noise_std;
  return std::sqrt(2.0) * position_noise_std(s) / dt;
}

/// Default velocity cut-off [Hz] for a loop of bandwidth `kappa` [1/s] (the controller's
/// K = kappa M): a filter whose lag stays small inside the loop's bandwidth, f_c =
/// 5 kappa / (2 pi), lowered until the noise of the filtered velocity's change per
/// sample, a sigma sqrt(2 / (2 - a)) (a white input of std sigma), is at most
/// `velocity_step` [rad/s per sample], but not below 1.5 kappa / (2 pi) (beyond that the
/// filter's lag takes the loop's phase margin); 0 (no filter) for a noiseless velocity.
inline double derived_velocity_cutoff(double sigma, double dt, double kappa, double velocity_step) noexcept {
  if (!(sigma > 0.0)) return 0.0;
  const double two_pi = 6.283185307179586;
  const double f_hi = 5.0 * kappa / two_pi, f_lo = 1.5 * kappa / two_pi;
  // the step noise is increasing in a: solve a sqrt(2 / (2 - a)) sigma = velocity_step for a
  const double target = velocity_step / sigma;
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < 60; ++i) {
    const double a = 0.5 * (lo + hi);
    (a * std::sqrt(2.0 / (2.0 - a)) > target ? hi : lo) = a;
  }
  const double f = -std::log(1.0 - lo) / (two_pi * dt);
  return std::fmax(f_lo, std::fmin(f_hi, f));
}

/// Default crossover of the complementary joint-position filter [rad/s]: where the
/// velocity's noise integrated over a period equals the position's, w_c = sigma_v /
/// sigma_q (both white: below w_c the encoder is the better source, above it the
/// velocity), within [2 pi 1 Hz, 0.5 / dt]; 0 (no filter) for a noiseless position or a
/// differentiated velocity (it carries the position's own noise: nothing to gain).
inline double derived_position_crossover(const JointSensor& s, double dt) noexcept {
  const double sq = position_noise_std(s);
  if (!(sq > 0.0) || s.velocity == VelocitySource::difference) return 0.0;
  const double w = s.qd_noise_std / sq;
  return std::fmin(0.5 / dt, std::fmax(6.283185307179586, w));
}

/// Default time constant of the complementary tip filter [s]: 0 without a tip sensor,
/// else 0.1 s (the residual x_m - FK(q_m) holds only the kinematic model's error and the
/// noise, both slow next to the loop).
inline double derived_x_time_constant(double x_noise_std) noexcept { return x_noise_std > 0.0 ? 0.1 : 0.0; }

/// Whether the loop's joints are read through the observer (estimator resolved:
/// automatic takes it for a noisy velocity when the user set neither joint filter).
inline bool uses_observer(const JointSensor& s, double dt) noexcept {
  if (s.estimator == JointEstimator::observer) return true;
  if (s.estimator == JointEstimator::filter) return false;
  return velocity_noise_std(s, dt) > 0.0 && std::isnan(s.velocity_cutoff) && std::isnan(s.position_crossover);
}

/// The observer's steady-state gain (header comment) and what its noise does to the
/// controller: step_cov is the covariance of the change per sample of the estimate's
/// noise [q_hat, qd_hat, d_hat], from the stationary covariance S = A S A^T + L R L^T of
/// that noise (A = (I - L H) F): (A - I) S (A - I)^T + L R L^T.
struct ObserverGain {
  Eigen::Matrix<double, 3, 2> L = Eigen::Matrix<double, 3, 2>::Zero();  ///< column 1 zero: no velocity sensor
  Eigen::Matrix3d step_cov = Eigen::Matrix3d::Zero();
  double fastest_rate = 0.0;  ///< -ln(min |eig(A)|) / dt [1/s]: the error dynamics' fastest mode

  /// Standard deviation of the change per sample of k_q q_hat + k_v qd_hat [N m for
  /// gains in N m/rad and N m s/rad]: what the noise does to a torque through them.
  double step_noise(double k_q, double k_v) const noexcept {
    const Eigen::Vector3d c(k_q, k_v, 0.0);
    return std::sqrt(std::fmax(0.0, c.dot(step_cov * c)));
  }
};

/// The gain of the header comment for position noise s_q [rad], velocity noise s_v
/// [rad/s] (velocity_measured; otherwise unused), period dt and process intensity w
/// [rad^2/s^5]. s_q is floored at s_v dt (and 1e-12): no position is known better than
/// the velocity sensor moves it in one period (an exact position would make the gain
/// singular). Configuration time.
inline ObserverGain observer_gain(double s_q, double s_v, bool velocity_measured, double dt, double w) noexcept {
  using M3 = Eigen::Matrix3d;
  const double sq = std::fmax(std::fmax(s_q, velocity_measured ? s_v * dt : 0.0), 1e-12);
  const double rq = sq * sq, rv = s_v * s_v;
  const bool two = velocity_measured && rv > 0.0;
  M3 F;
  F << 1.0, dt, 0.5 * dt * dt, 0.0, 1.0, dt, 0.0, 0.0, 1.0;
  M3 P = M3::Zero();
  P.diagonal() << rq, two ? rv : rq / (dt * dt), 1.0;
  Eigen::Matrix<double, 3, 2> L = Eigen::Matrix<double, 3, 2>::Zero();
  for (int it = 0; it < 2000000; ++it) {
    M3 Pm = F * P * F.transpose();
    Pm(2, 2) += w * dt;
    if (two) {
      Eigen::Matrix2d S = Pm.topLeftCorner<2, 2>();
      S(0, 0) += rq;
      S(1, 1) += rv;
      L = Pm.leftCols<2>() * S.inverse();
    } else {
      L.col(0) = Pm.col(0) / (Pm(0, 0) + rq);
      L.col(1).setZero();
    }
    M3 KH = M3::Zero();
    KH.leftCols<2>() = L;
    M3 Pn = (M3::Identity() - KH) * Pm;
    Pn = 0.5 * (Pn + Pn.transpose()).eval();
    const double change = (Pn - P).cwiseAbs().maxCoeff() / std::fmax(Pn.cwiseAbs().maxCoeff(), 1e-300);
    P = Pn;
    if (change < 1e-13) break;
  }
  ObserverGain g;
  g.L = L;
  M3 KH = M3::Zero();
  KH.leftCols<2>() = L;
  const M3 A = (M3::Identity() - KH) * F;
  Eigen::Matrix2d R = Eigen::Matrix2d::Zero();
  R(0, 0) = rq;
  R(1, 1) = two ? rv : 0.0;
  const M3 LRL = L * R * L.transpose();
  M3 S = LRL;
  for (int it = 0; it < 2000000; ++it) {
    const M3 Sn = A * S * A.transpose() + LRL;
    const double change = (Sn - S).cwiseAbs().maxCoeff() / std::fmax(Sn.cwiseAbs().maxCoeff(), 1e-300);
    S = Sn;
    if (change < 1e-13) break;
  }
  const M3 AI = A - M3::Identity();
  g.step_cov = AI * S * AI.transpose() + LRL;
  const double zmin = Eigen::EigenSolver<M3>(A, false).eigenvalues().cwiseAbs().minCoeff();
  g.fastest_rate = zmin > 0.0 ? -std::log(zmin) / dt : std::numeric_limits<double>::infinity();
  return g;
}

/// Largest process intensity in [1e-10, 1e8] [rad^2/s^5] (the fastest observer) with
/// ok(observer_gain(..., w)) true, by bisection on log10 w to 1e-3 decades (ok must hold
/// for all w below a threshold: the noise grows with w); 1e-10 if none.
template <class Ok>
double largest_observer_intensity(const JointSensor& s, double dt, Ok&& ok) noexcept {
  const bool measured = s.velocity == VelocitySource::measured;
  auto good = [&](double lw) {
    return ok(observer_gain(position_noise_std(s), s.qd_noise_std, measured, dt, std::pow(10.0, lw)));
  };
  double lo = -10.0, hi = 8.0;
  if (good(hi)) return std::pow(10.0, hi);
  if (!good(lo)) return std::pow(10.0, lo);
  while (hi - lo > 1e-3) {
    const double m = 0.5 * (lo + hi);
    (good(m) ? lo : hi) = m;
  }
  return std::pow(10.0, lo);
}

/// Default process intensity of joint j's observer [rad^2/s^5] (the loop,
/// rac/task/chain_simulation.hpp, asks torque_step = 0.02 N m: a mean |dtau| of 0.016
/// N m per sample, a third of the claim's chattering bound): the largest w
///  - whose noise changes the torque per sample by at most torque_step (standard
///    deviation), step_noise(k_q, k_v) <= torque_step, with k_v = K_jj the joint's own
///    velocity gain and k_q = alpha max_i K_ii (the position reaches every joint's
///    torque through K J^+ alpha J), and
///  - whose velocity changes per sample by at most a quarter of the raw velocity's
///    sqrt(2) s_v, and
///  - whose fastest error mode is no faster than 0.5 / dt (the position crossover's
///    bound): beyond these the observer buys little, and a light joint whose estimate
///    follows its own noise shakes the arm through the coupled inertia (measured on the
///    Panda's wrist, and with an almost exact position).
inline double derived_observer_intensity(const JointSensor& s, double dt, double k_q, double k_v,
                                         double torque_step) noexcept {
  const double raw_step = std::sqrt(2.0) * velocity_noise_std(s, dt);
  return largest_observer_intensity(s, dt, [&](const ObserverGain& g) {
    return g.step_noise(k_q, k_v) <= torque_step && std::sqrt(std::fmax(0.0, g.step_cov(1, 1))) <= 0.25 * raw_step &&
           g.fastest_rate <= 0.5 / dt;
  });
}

/// The joint-velocity low-pass of the header comment, on joint vectors of type Vec
/// (fixed or bounded dynamic size). reset() before a run; no allocation afterwards.
template <class Vec>
class VelocityFilter {
 public:
  VelocityFilter() = default;
  /// cutoff [Hz] (0: pass through), dt [s].
  VelocityFilter(double cutoff, double dt) noexcept
      : a_(cutoff > 0.0 ? 1.0 - std::exp(-6.283185307179586 * cutoff * dt) : 1.0) {}
  void reset() noexcept { started_ = false; }
  bool active() const noexcept { return a_ < 1.0; }
  /// Filters v in place.
  void apply(Vec& v) noexcept {
    if (!active()) return;
    if (!v.allFinite()) return;  // a fault passes as it is, the state stays
    if (!started_) {
      y_ = v;
      started_ = true;
      return;
    }
    y_ += a_ * (v - y_);
    v = y_;
  }

 private:
  double a_ = 1.0;
  bool started_ = false;
  Vec y_;
};

/// The complementary joint-position filter of the header comment (after the velocity
/// filter: it integrates the filtered velocity). reset() before a run.
template <class Vec>
class PositionFilter {
 public:
  PositionFilter() = default;
  /// crossover [rad/s] (0: pass through), dt [s].
  PositionFilter(double crossover, double dt) noexcept
      : b_(crossover > 0.0 ? 1.0 - std::exp(-crossover * dt) : 1.0), dt_(dt) {}
  void reset() noexcept { started_ = false; }
  bool active() const noexcept { return b_ < 1.0; }
  /// Filters q in place, qd the (filtered) velocity of the same sample.
  void apply(Vec& q, const Vec& qd) noexcept {
    if (!active()) return;
    if (!q.allFinite() || !qd.allFinite()) return;  // a fault passes as it is, the state stays
    if (!started_) {
      y_ = q;
      started_ = true;
      return;
    }
    y_ += dt_ * qd;
    y_ += b_ * (q - y_);
    q = y_;
  }

 private:
  double b_ = 1.0, dt_ = 0.0;
  bool started_ = false;
  Vec y_;
};

}  // namespace rac

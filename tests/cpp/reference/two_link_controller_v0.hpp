// tests/cpp/reference/two_link_controller_v0.hpp: rac::Controller as it was before it
// became an interface to the generic TaskController (commit fb0f5db, rac/controller.hpp),
// kept as the computed reference that tests/cpp/test_task_two_link.cpp replays the new
// class against (every law, regressor form, estimator, joint terms, measured X_dot, V,
// faults). Its composite law is the update before issue 24 (composite_law_v0.hpp), so that
// the new update is replayed against the old one too. Test-only; not installed.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

#include "rac/adaptation/composite.hpp"
#include "reference/composite_law_v0.hpp"  // the composite law before issue 24
#include "rac/adaptation/filtered_regressor.hpp"
#include "rac/arm_parameters.hpp"
#include "rac/controller_config.hpp"
#include "rac/dynamics.hpp"
#include "rac/fault_policy.hpp"
#include "rac/kinematics.hpp"
#include "rac/path.hpp"
#include "rac/regressor.hpp"

namespace rac_reference {

using namespace rac;

/// The torque, the status and the diagnostics of one step.
struct ControlOutputV0 {
  Vec2 tau = Vec2::Zero();       ///< joint torque to apply [N m]
  std::uint32_t status = status::kOk;  ///< bits of rac::status
  Vec2 e = Vec2::Zero();         ///< task error Xd - X [m]
  Vec2 e_dot = Vec2::Zero();     ///< Xd_dot - Xdot [m/s]
  Vec2 Z_x = Vec2::Zero();       ///< eq. (12) [m/s]
  Vec2 Z_q = Vec2::Zero();       ///< eq. (16) [rad/s]
  Vec2 q_dot_p = Vec2::Zero();   ///< eq. (14) [rad/s]
  Vec2 q_ddot_p = Vec2::Zero();  ///< eq. (15) [rad/s^2]
  Vec2 u_a = Vec2::Zero();       ///< adaptive term [N m]
  Vec2 u_r = Vec2::Zero();       ///< robust term [N m]
  double rho = 0.0;              ///< robust gain used [N m]
  double V = 0.0;                ///< eq. (28) with Gamma^-1; 0 unless has_true_parameters
  bool saturated = false;        ///< torque limit acted
  bool projected = false;        ///< P_hat projection acted
};

/// Robust adaptive task-space controller (eq. 38) and its baselines.
/// Construct with a validated config (throws std::invalid_argument); then call
/// step() once per period: noexcept, no allocation, never a non-finite torque.
class ControllerV0 {
 public:
  explicit ControllerV0(const ControllerConfig& config = ControllerConfig{}) : cfg_(config) {
    cfg_.validate();
    theta_k_ = theta(cfg_.known);
    if (cfg_.adapts()) Gamma_inv_ = cfg_.Gamma.llt().solve(Mat5::Identity());
    else Gamma_inv_.setZero();
    Gamma_diagonal_ = cfg_.Gamma.isDiagonal(0.0);
    Gamma_diag_ = cfg_.Gamma.diagonal();
    Gamma_inv_diag_ = Gamma_inv_.diagonal();
    const double tf = cfg_.qdd_filter_time_constant;
    qdd_beta_ = tf > 0.0 ? cfg_.dt / (tf + cfg_.dt) : 1.0;
    configure_adaptation();
    check_derived();
    reset();
  }

  /// Restore the initial state (P_hat = P_hat0, filters cleared). No allocation.
  void reset() noexcept {
    P_hat_ = cfg_.P_hat0;
    d_hat_.setZero();
    filt_.reset();
    law_.reset();
    qd_prev_.setZero();
    qdd_hat_.setZero();
    have_prev_ = false;
    q_safe_.setZero();
    have_safe_ = false;
    fault_.reset();
    out_ = ControlOutputV0{};
  }

  /// One control period. Returns the output (valid until the next call).
  const ControlOutputV0& step(const Measurement& m, const Reference& r) noexcept { return step_impl(m, r, nullptr); }

  /// The same period for a caller that already holds tq = trig(m.q) (the closed loop
  /// shares the plant's): saves one sin/cos pair per angle. Identical to step(m, r)
  /// when tq == trig(m.q); ignored on the fault path.
  const ControlOutputV0& step(const Measurement& m, const Reference& r, const Trig& tq) noexcept {
    return step_impl(m, r, &tq);
  }

 private:
  static bool within(const Vec2& v, double L) noexcept { return (std::abs(v[0]) <= L) & (std::abs(v[1]) <= L); }

  const ControlOutputV0& step_impl(const Measurement& m, const Reference& r, const Trig* tq) noexcept {
    ControlOutputV0& o = out_;
    o.saturated = o.projected = false;
    o.status = status::kOk;

    // Faults: leave P_hat and filters untouched, return the safe torque. Fast path:
    // |x| <= L (L finite) holds for every input iff none is NaN, Inf or out of range;
    // otherwise the detailed checks below name the fault.
    const double L = cfg_.input_limit;
    const bool fine = within(m.q, L) & within(m.qd, L) & within(m.X, L) & (!m.has_X_dot || within(m.X_dot, L)) &
                      within(r.Xd, L) & within(r.Xd_dot, L) & within(r.Xd_ddot, L);
    if (!fine) {
      const bool xdot_ok = !m.has_X_dot || all_finite(m.X_dot);
      if (!(all_finite(m.q) && all_finite(m.qd) && all_finite(m.X) && xdot_ok && all_finite(r.Xd) &&
            all_finite(r.Xd_dot) && all_finite(r.Xd_ddot)))
        return fault(m, status::kFaultNonFinite);
      if (m.q.cwiseAbs().maxCoeff() > L || m.qd.cwiseAbs().maxCoeff() > L || m.X.cwiseAbs().maxCoeff() > L ||
          (m.has_X_dot && m.X_dot.cwiseAbs().maxCoeff() > L) || r.Xd.cwiseAbs().maxCoeff() > L ||
          r.Xd_dot.cwiseAbs().maxCoeff() > L || r.Xd_ddot.cwiseAbs().maxCoeff() > L)
        return fault(m, status::kFaultRange);
    }

    const Trig tr = tq ? *tq : trig(m.q);
    const double lj1 = cfg_.jacobian_lengths[0], lj2 = cfg_.jacobian_lengths[1];
    const Mat2 J = jacobian(lj1, lj2, tr);
    const Vec2 Xdot = m.has_X_dot ? m.X_dot : Vec2(J * m.qd);  // eq. (6)
    o.e = r.Xd - m.X;
    o.e_dot = r.Xd_dot - Xdot;

    Vec2 tau;
    std::uint32_t st = status::kOk;
    Vec5 P_dot = Vec5::Zero();
    if (cfg_.law == Law::pd_gravity) {
      tau = J.transpose() * (cfg_.Kp.cwiseProduct(o.e) + cfg_.Kd.cwiseProduct(o.e_dot)) + gravity(theta_k_, tr);
      o.Z_x = cfg_.alpha * o.e + o.e_dot;
      o.Z_q.setZero();
      o.q_dot_p.setZero();
      o.q_ddot_p.setZero();
      o.u_a.setZero();
      o.u_r.setZero();
      o.rho = 0.0;
    } else {
      const Vec2 Xdot_p = cfg_.alpha * o.e + r.Xd_dot;          // eq. (11)
      o.Z_x = Xdot_p - Xdot;                                    // eq. (12)
      const Vec2 Xddot_p = cfg_.alpha * o.e_dot + r.Xd_ddot;    // derivative of eq. (11)
      Mat2 Jinv;
      if (pseudo_inverse(J, jacobian_det(lj1, lj2, tr), Jinv)) st |= status::kSingular;
      const Mat2 Jd = jacobian_dot(lj1, lj2, tr, m.qd);
      o.q_dot_p = Jinv * Xdot_p;                                // eq. (14)
      o.q_ddot_p = Jinv * (Xddot_p - Jd * o.q_dot_p);           // eq. (15), errata C1
      o.Z_q = o.q_dot_p - m.qd;                                 // eq. (16)

      const Mat25 Ysl = regressor_slotine_li(tr, m.qd, o.q_dot_p, o.q_ddot_p);
      // Nominal part M_k qdd_p + C_k qd_p + G_k = Ysl theta_k (linearity in theta).
      tau = Ysl * theta_k_ + cfg_.K.cwiseProduct(o.Z_q) + J.transpose() * o.e;

      if (cfg_.adapts()) {
        if (cfg_.regressor == RegressorForm::slotine_li) {
          o.u_a = Ysl * P_hat_;
          if (extended_) adapt_prepare(tr, m.qd, Ysl, o);  // joint terms, filtered torque model
          else P_dot = gamma_times(Ysl.transpose() * o.Z_q);
        } else {
          // Printed eq. (26): qdd from a backward difference of qd, optionally low-passed.
          const Vec2 raw = have_prev_ ? Vec2((m.qd - qd_prev_) / cfg_.dt) : Vec2::Zero();
          qdd_next_ = qdd_hat_ + qdd_beta_ * (raw - qdd_hat_);
          const Mat25 W = regressor(tr, m.qd, qdd_next_);
          o.u_a = W * P_hat_;
          P_dot = gamma_times(W.transpose() * o.Z_q);
        }
        tau += o.u_a;
      } else {
        o.u_a.setZero();
      }

      if (cfg_.uses_robust()) {
        o.rho = cfg_.rho_mode == RhoMode::constant ? cfg_.rho
                                                   : cfg_.xi_f0 + cfg_.xi_f1 * m.qd.norm() + cfg_.xi_t;  // eq. (33)
        const double n = o.Z_q.norm();
        if (cfg_.robust_mode == RobustMode::discontinuous)
          o.u_r = n > 0.0 ? Vec2(o.rho / n * o.Z_q) : Vec2::Zero();  // eq. (36)
        else
          o.u_r = (o.rho / std::max(n, cfg_.boundary_layer)) * o.Z_q;  // docs/errata.md C6
        tau += o.u_r;
      } else {
        o.u_r.setZero();
        o.rho = 0.0;
      }
    }

    // Check first, then clip: the torque limit never hides a non-finite torque.
    if (!all_finite(tau)) return fault(m, status::kFaultNumerical);
    if (cfg_.torque_limit) {
      const Vec2 clipped = tau.cwiseMax(-cfg_.tau_max).cwiseMin(cfg_.tau_max);
      if (clipped != tau) {
        o.saturated = true;
        st |= status::kSaturated;
      }
      tau = clipped;
    }

    Vec5 P_next = P_hat_;
    const bool joint_terms_adapt = cfg_.adapts() && extended_;
    if (joint_terms_adapt) {
      d_next_ = d_hat_;
      if (adapt_update(o, o.saturated && cfg_.freeze_adaptation_when_saturated, P_next, d_next_)) {
        o.projected = true;
        st |= status::kProjected;
      }
    } else if (cfg_.adapts() && !(o.saturated && cfg_.freeze_adaptation_when_saturated)) {
      P_next += cfg_.dt * P_dot;
      if (cfg_.projection) {
        const Vec5 c = P_next.cwiseMax(cfg_.P_min).cwiseMin(cfg_.P_max);
        if (c != P_next) {
          o.projected = true;
          st |= status::kProjected;
        }
        P_next = c;
      }
    }

    if (!(all_finite(tau) && all_finite(P_next))) return fault(m, status::kFaultNumerical);

    if (cfg_.has_true_parameters)
      o.V = lyapunov(o.e, o.Z_q, mass_matrix(cfg_.theta_true, tr), (cfg_.theta_true - theta_k_) - P_hat_);
    else
      o.V = 0.0;

    o.tau = tau;
    o.status = st;
    P_hat_ = P_next;
    if (joint_terms_adapt) d_hat_ = d_next_;  // copied only when the joint terms adapt
    if (cfg_.regressor == RegressorForm::acceleration) {
      qdd_hat_ = qdd_next_;
      qd_prev_ = m.qd;
      have_prev_ = true;
    }
    q_safe_ = m.q;
    have_safe_ = true;
    fault_.good(tau);
    return o;
  }

 public:
  /// eq. (28) with Gamma^-1: V = e'e/2 + Z_q' M Z_q / 2 + P_tilde' Gamma^-1 P_tilde / 2
  /// (the last term only for the adaptive laws).
  double lyapunov(const Vec2& e, const Vec2& Z_q, const Mat2& M, const Vec5& P_tilde) const noexcept {
    double V = 0.5 * e.squaredNorm() + 0.5 * Z_q.dot(M * Z_q);
    // Diagonal Gamma: Gamma^-1 is diagonal too (its zeros add nothing to the product).
    if (cfg_.adapts())
      V += 0.5 * P_tilde.dot(Gamma_diagonal_ ? Vec5(Gamma_inv_diag_.cwiseProduct(P_tilde)) : Vec5(Gamma_inv_ * P_tilde));
    return V;
  }

  const ControlOutputV0& output() const noexcept { return out_; }
  const Vec5& P_hat() const noexcept { return P_hat_; }
  /// Overwrite the estimate (e.g. a warm start), validated as P_hat0 is by the
  /// constructor: finite, inside [P_min, P_max] with projection, and giving a finite
  /// gravity model theta_k + P. Throws std::invalid_argument (the estimate is kept).
  void set_P_hat(const Vec5& P) {
    if (!all_finite(P)) throw std::invalid_argument("Controller.set_P_hat: P_hat must be finite");
    if (cfg_.projection && !((P.array() >= cfg_.P_min.array()).all() && (P.array() <= cfg_.P_max.array()).all()))
      throw std::invalid_argument("Controller.set_P_hat: P_hat must lie inside [P_min, P_max] when projection is on");
    if (!all_finite(Vec5(theta_k_ + P)))
      throw std::invalid_argument("Controller.set_P_hat: theta_k + P_hat must be finite");
    P_hat_ = P;
  }
  const Vec5& theta_known() const noexcept { return theta_k_; }
  /// Estimated joint terms [b_1, b_2, F_v,1, F_v,2, F_c,1, F_c,2] (zero unless Gamma_joint > 0).
  const JointTerms& joint_terms() const noexcept { return d_hat_; }
  /// The adaptive law of the extended parameter vector [P_hat; joint terms] (gain, Gram
  /// matrix of the filtered regressor, last prediction error); in use when
  /// uses_adaptive_law() (composite, joint terms, dead zone or leakage configured).
  const CompositeLawV0<2, 11>& adaptive_law() const noexcept { return law_; }
  bool uses_adaptive_law() const noexcept { return extended_; }
  /// Filtered regressor W_f and filtered torque of the composite law (2 x 11, [N m]).
  const adaptation::FilteredRegressor<2, 11>& filtered_model() const noexcept { return filt_; }
  const ControllerConfig& config() const noexcept { return cfg_; }

 private:
  // J^-1, or near a singularity the damped least-squares inverse
  // J^T (J J^T + lambda^2 I)^-1 with lambda^2 = damping^2 (1 - (det/singular_det)^2).
  // Returns true when damping acted.
  bool pseudo_inverse(const Mat2& J, double det, Mat2& Jinv) const noexcept {
    const double d0 = cfg_.singular_det;
    if (std::abs(det) >= d0) {
      Jinv << J(1, 1), -J(0, 1), -J(1, 0), J(0, 0);
      Jinv /= det;
      return false;
    }
    const double ratio = det / d0;
    const double lambda2 = cfg_.damping * cfg_.damping * (1.0 - ratio * ratio);
    Mat2 A = J * J.transpose();
    A(0, 0) += lambda2;
    A(1, 1) += lambda2;
    const double inv_det_A = 1.0 / (A(0, 0) * A(1, 1) - A(0, 1) * A(1, 0));
    Mat2 Ainv;
    Ainv << A(1, 1), -A(0, 1), -A(1, 0), A(0, 0);
    Jinv = J.transpose() * (Ainv * inv_det_A);
    return true;
  }

  // ---- adaptive law beyond the paper's gradient (rac/adaptation/) ----
  using Mat2P = Eigen::Matrix<double, 2, 11>;
  using VecP = Eigen::Matrix<double, 11, 1>;

  void configure_adaptation() noexcept {
    const bool joint = (cfg_.Gamma_joint.array() != 0.0).any();
    composite_ = cfg_.estimator == Estimator::composite;
    extended_ = cfg_.adapts() && cfg_.regressor == RegressorForm::slotine_li &&
                (composite_ || joint || cfg_.dead_zone > 0.0 || cfg_.leakage != adaptation::Leakage::none);
    joint_terms_ = joint;
    adaptation::CompositeLaw<2, 11>::Config c;
    c.Gamma.setZero();
    c.Gamma.topLeftCorner<5, 5>() = cfg_.Gamma;
    c.Gamma.bottomRightCorner<6, 6>().diagonal() = cfg_.Gamma_joint;
    c.prediction_gain = composite_ ? cfg_.prediction_gain : 0.0;
    c.normalisation = cfg_.prediction_normalisation;
    c.gain_update = cfg_.gain_update;
    c.forgetting = cfg_.forgetting;
    c.gain_bound = cfg_.gain_bound;
    c.modification.dead_zone = cfg_.dead_zone;
    c.modification.leakage = cfg_.leakage;
    c.modification.leakage_gain = cfg_.leakage_gain;
    c.box.enabled = cfg_.projection;
    c.box.lo << cfg_.P_min, -cfg_.joint_max.head<2>(), 0.0, 0.0, 0.0, 0.0;
    c.box.hi << cfg_.P_max, cfg_.joint_max;
    c.center << cfg_.P_hat0, JointTerms::Zero();
    law_.configure(c);
    filt_.configure(cfg_.prediction_bandwidth, cfg_.dt);
    Wext_.setZero();
    y_f_.setZero();
  }

  // [b, F_v v, F_c tanh(v / v_c)] columns of the joint terms at velocity v.
  Eigen::Matrix<double, 2, 6> joint_columns(const Vec2& v) const noexcept {
    Eigen::Matrix<double, 2, 6> Y = Eigen::Matrix<double, 2, 6>::Zero();
    const double vc = cfg_.coulomb_velocity;
    Y(0, 0) = 1.0;
    Y(1, 1) = 1.0;
    Y(0, 2) = v[0];
    Y(1, 3) = v[1];
    Y(0, 4) = std::tanh(v[0] / vc);
    Y(1, 5) = std::tanh(v[1] / vc);
    return Y;
  }

  // Tracking regressor [Ysl, joint columns at qd_p] (u_a gains the joint terms) and, for
  // the composite law, one sample of the filtered torque model with the torque applied
  // over the last period (out_.tau still holds it here).
  void adapt_prepare(const Trig& tr, const Vec2& qd, const Mat25& Ysl, ControlOutputV0& o) noexcept {
    Wext_.leftCols<5>() = Ysl;
    if (joint_terms_) {
      Wext_.rightCols<6>() = joint_columns(o.q_dot_p);
      o.u_a += Wext_.rightCols<6>() * d_hat_;
    }
    if (composite_) {
      Mat2P YM = Mat2P::Zero(), Y2 = Mat2P::Zero();
      YM.leftCols<5>() = adaptation::two_link_momentum_regressor(tr, qd);
      Y2.leftCols<5>() = adaptation::two_link_lagrange_regressor(tr, qd);
      if (joint_terms_) Y2.rightCols<6>() = joint_columns(qd);
      filt_.update(YM, Y2, o.tau);
      y_f_ = filt_.tau_f() - filt_.W_f().leftCols<5>() * theta_k_;
    }
  }

  // One update of [P_hat; joint terms]; returns true when the box acted.
  bool adapt_update(const ControlOutputV0& o, bool freeze, Vec5& P_next, JointTerms& d_next) noexcept {
    VecP x;
    x << P_hat_, d_hat_;
    const adaptation::UpdateInfo info = law_.update(x, Wext_, o.Z_q, filt_.W_f(), y_f_, cfg_.dt, freeze);
    P_next = x.head<5>();
    d_next = x.tail<6>();
    return info.projected;
  }

  Vec5 gamma_times(const Vec5& v) const noexcept {
    if (Gamma_diagonal_) return Gamma_diag_.cwiseProduct(v);
    return cfg_.Gamma * v;
  }

  // The safe torque of a faulted step (rac/fault_policy.hpp): P_hat and the filters
  // are left untouched; the status carries the fault bit and the policy's kSafe* bits.
  const ControlOutputV0& fault(const Measurement& m, std::uint32_t bit) noexcept {
    ControlOutputV0& o = out_;
    const double L = cfg_.input_limit;
    const bool q_ok = all_finite(m.q) && m.q.cwiseAbs().maxCoeff() <= L;
    const bool qd_ok = all_finite(m.qd) && m.qd.cwiseAbs().maxCoeff() <= L;
    const bool have_q = q_ok || have_safe_;
    const Vec2& q = q_ok ? m.q : q_safe_;
    auto gravity_of = [&](bool estimated, Vec2& g) noexcept {
      if (!have_q) return false;
      // The best static model: G of theta_k + P_hat plus the estimated constant joint
      // torques b (joint_terms()[0:2]; zero unless Gamma_joint estimates them).
      g = estimated ? Vec2(gravity(Vec5(theta_k_ + P_hat_), trig(q)) + d_hat_.head<2>()) : gravity(theta_k_, trig(q));
      return true;
    };
    Vec2 tau;
    const std::uint32_t bits = fault_.safe_torque(cfg_.fault_policy, cfg_.fault_damping, cfg_.fault_hold_time,
                                                  cfg_.dt, qd_ok ? &m.qd : nullptr, cfg_.torque_limit,
                                                  cfg_.tau_max, gravity_of, tau);
    o = ControlOutputV0{};
    o.tau = tau;
    o.status = bit | bits;
    o.saturated = (bits & status::kSaturated) != 0;
    return o;
  }

  // Quantities derived from a valid config must be finite too (a nominal arm of
  // lengths and masses 1e200 passes validate() but gives theta_k = Inf).
  void check_derived() const {
    auto need = [](bool ok, const char* what) {
      if (!ok) throw std::invalid_argument(std::string("ControllerConfig.") + what);
    };
    need(all_finite(theta_k_), "known gives a non-finite theta_k (eq. 45): lengths and masses too large");
    // M_k at cos q2 = +-1 and |G_k| <= th4 + th5: the model terms of every step.
    need(std::isfinite(theta_k_[0] + theta_k_[2] + 2.0 * std::abs(theta_k_[1])) &&
             std::isfinite(std::abs(theta_k_[3]) + std::abs(theta_k_[4])),
         "known gives a non-finite nominal M_k or G_k: lengths and masses too large");
    need(all_finite(Gamma_inv_), "Gamma gives a non-finite Gamma^-1 (ill-conditioned)");
    need(std::isfinite(qdd_beta_), "qdd_filter_time_constant gives a non-finite filter gain");
    need(all_finite(Vec5(theta_k_ + cfg_.P_hat0)), "P_hat0 gives a non-finite theta_k + P_hat0");
    if (cfg_.projection)
      need(all_finite(Vec5(theta_k_ + cfg_.P_min)) && all_finite(Vec5(theta_k_ + cfg_.P_max)),
           "P_min/P_max give a non-finite theta_k + P");
    if (cfg_.has_true_parameters)
      need(all_finite(Vec5(cfg_.theta_true - theta_k_)), "theta_true - theta_k is not finite");
  }

  ControllerConfig cfg_;
  Vec5 theta_k_;
  Mat5 Gamma_inv_;
  Vec5 Gamma_diag_, Gamma_inv_diag_;
  bool Gamma_diagonal_ = true;
  double qdd_beta_ = 1.0;
  Vec5 P_hat_;
  Vec2 qd_prev_, qdd_hat_, qdd_next_ = Vec2::Zero();
  bool have_prev_ = false;
  Vec2 q_safe_;
  bool have_safe_ = false;
  FaultResponse<2> fault_;
  ControlOutputV0 out_;
  bool extended_ = false, composite_ = false, joint_terms_ = false;
  CompositeLawV0<2, 11> law_;
  adaptation::FilteredRegressor<2, 11> filt_;
  Mat2P Wext_ = Mat2P::Zero();
  Vec2 y_f_ = Vec2::Zero();
  JointTerms d_hat_ = JointTerms::Zero();
  JointTerms d_next_ = JointTerms::Zero();  // the update's result before the finiteness check
};

}  // namespace rac_reference

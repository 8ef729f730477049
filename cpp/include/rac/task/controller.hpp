// rac/task/controller.hpp: the law of eq. (38) written once for any arm model and
// any task space: TaskController<Model, Task> (a template; no virtual calls).
// Model: rac/task/two_link_model.hpp (the paper's arm in closed form) or
// rac/task/chain_model.hpp (SerialChain<N> from a URDF). Task: planar_position.hpp
// (M = 2, the paper), position3.hpp (M = 3), pose.hpp (M = 6).
//
// Per period, at the measured (q, qd), with the task terms e, X_dot_p, X_ddot_p, J,
// J_dot of the task space (rac/task/task_types.hpp):
//
//   J^+      = J^T (J J^T + lambda^2 I)^-1          (rac/task/damped_inverse.hpp)
//   qd_0     = k_0 (q_posture - q)                   (posture, only if N > M)
//   w        = X_dot_p - J qd_0
//   qd_p     = J^+ w + qd_0 = J^+ X_dot_p + (I - J^+ J) qd_0               (eq. 14)
//   qdd_p    = J^+ (X_ddot_p - J_dot qd_p)
//            + (I - J^+ J) (J_dot^T (J J^T)^-1 w - k_0 qd)                  (eq. 15)
//   Z_q      = qd_p - qd                                                     (eq. 16)
//   tau      = M_k qdd_p + C_k qd_p + g_k + K Z_q + J^T e + u_a + u_r         (eq. 38)
//   u_a      = W P_hat,  W = Y_sl(q, qd, qd_p, qdd_p) of the unknown parameters
//              (or the printed eq. 26, W = Y(q, qd, qdd_hat), qdd_hat a low-passed
//              backward difference of qd: RegressorForm::acceleration, documented unstable)
//   u_r      = rho Z_q / |Z_q| (eq. 36) or rho Z_q / max(|Z_q|, eps) (boundary layer)
//   rho      = constant or xi_f0 + xi_f1 |qd| + xi_t                         (eq. 33)
//   P_hat'   = Gamma W^T Z_q, explicit Euler at the controller rate, optional box
//              projection
//   optionally one block of 10 parameters as a physically consistent rigid body
//   (rac/adaptation/consistent.hpp): pi = pi_0 + P_hat[b, b+10) with the drive
//   y = W_b^T Z_q, by the natural gradient on the log-det Bregman divergence
//   (J(pi)' = gamma J(pi) S(y) J(pi)) or by the gradient step with Gamma's block and
//   projection onto {J(pi) >= 0, mass interval, centre-of-mass box}; the other
//   parameters as above.
//   In V the block's Gamma^-1 term becomes the divergence D(J || J_hat) / gamma,
//   whose rate cancels the same tracking term -y^T pi~.
//   Beyond the gradient law, on models with a fixed parameter vector and a filtered
//   torque model (TwoLinkModel: momentum_regressor(), lagrange_regressor()): joint
//   terms [b, F_v, F_c] appended to W (columns 1, qd_p, tanh(qd_p / v_c) per joint) and
//   the composite law of rac/adaptation/composite.hpp (tracking plus filtered-torque
//   prediction error, bounded-gain forgetting, dead zone, leakage) on [P_hat; joint terms].
//   Velocity gate of the prediction error (prediction_gate_velocity v_g > 0): row i of
//   W_f and y_f (joint i's filtered torque) enters the composite law only when
//   |qd_i| >= v_g has held for the last 5 / lambda_f s (the filter's memory to e^-5):
//       eps_i, W_f,i <- 0   unless   |qd_i(t')| >= v_g for all t' in [t - 5 / lambda_f, t].
//   Near a velocity reversal the Coulomb column tanh(qd / v_c) is only a guess at the
//   friction's shape (Stribeck effect, the true smoothing velocity): there its error is
//   of the order of F_c, larger than the torque of small inertia parameters, and it
//   biases them (docs/adaptation.md, panda_identify). With v_g = 3 v_c the model is
//   within 1 % of sign(qd) F_c wherever a row is used. The tracking part is not gated.
//
// How the proof carries over to a redundant arm (docs/task.md). With an undamped
// J^+ (full row rank), J J^+ = I and J (I - J^+ J) = 0, so J qd_p = X_dot_p and
// Z_x = X_dot_p - J qd = J Z_q exactly, as in the paper. qdd_p above is the exact
// time derivative of qd_p (differentiate J^+ = J^T (J J^T)^-1: d/dt J^+ =
// (I - J^+ J) J_dot^T (J J^T)^-1 - J^+ J_dot J^+), so d/dt Z_q = qdd_p - qdd and the
// V of eq. (28), V = e^T e / 2 + Z_q^T M Z_q / 2 + P~^T Gamma^-1 P~ / 2, has
// V_dot = -alpha |e|^2 - Z_q^T K Z_q + (robust and unstructured terms) exactly as
// for the two-link arm: e^T e_dot = -alpha |e|^2 + e^T J Z_q and the J^T e term
// cancels the cross term (for the orientation error see so3.hpp). The null-space
// part of Z_q is one more component of Z_q, driven to zero by K; since
// J (I - J^+ J) = 0 the posture velocity does not move the task to first order
// (tested). With damping (lambda > 0) J J^+ != I: the proof's identity no longer
// holds, and status::kSingular says so. For M = N the null-space terms vanish and
// the law is the paper's (qdd_p = J^-1 (X_ddot_p - J_dot qd_p), docs/errata.md C1).
//
// step(m, r) takes an ArmMeasurement<N> and a TaskReference, or any types with their
// accessors (rac/task/task_types.hpp): rac::Controller passes the paper's two-link
// Measurement and Reference through without a copy.
//
// Diagnostics cost nothing when unread: the Lyapunov function V is not computed in
// step(); call lyapunov() with the true M and P~ when you want it (simulation only).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

#include <type_traits>
#include <utility>

#include "rac/adaptation/composite.hpp"
#include "rac/adaptation/options.hpp"
#include "rac/adaptation/consistent.hpp"
#include "rac/adaptation/filtered_regressor.hpp"
#include "rac/fault_policy.hpp"
#include "rac/law.hpp"
#include "rac/task/damped_inverse.hpp"
#include "rac/task/task_types.hpp"
#include "rac/types.hpp"

namespace rac {

namespace task_detail {
/// Models that offer the filtered torque model of the composite law (at their current
/// state: Y_M theta = M(q) qd, Y_2 theta the rest of the torque, rac/adaptation/
/// filtered_regressor.hpp) and a fixed parameter vector.
template <class M, class = void>
struct has_filtered_torque_model : std::false_type {};
template <class M>
struct has_filtered_torque_model<M, std::void_t<decltype(std::declval<const M&>().momentum_regressor()),
                                                decltype(std::declval<const M&>().lagrange_regressor())>>
    : std::bool_constant<(M::ParamVector::RowsAtCompileTime > 0)> {};
/// Models whose filtered torque model is computed on request, with the nominal model's
/// part given apart (ChainModel: torque_model(qd, Y_M, Y_2, m_k, l_k), any parameter count).
template <class M, class = void>
struct has_torque_model : std::false_type {};
template <class M>
struct has_torque_model<M, std::void_t<decltype(std::declval<M&>().torque_model(
                               std::declval<const typename M::VecN&>(), std::declval<typename M::Regressor&>(),
                               std::declval<typename M::Regressor&>(), std::declval<typename M::VecN&>(),
                               std::declval<typename M::VecN&>()))>> : std::true_type {};
}  // namespace task_detail

/// The joint terms of an N-joint configuration, [b_1 .. b_N, F_v,1 .. F_v,N, F_c,1 .. F_c,N].
template <int N>
using JointTermVector = BoundedMatrix<per_joint_v<N, 3>, 1, max_per_joint_v<N, 3>, 1>;

/// Configuration of TaskController<Model, Task>; validated once at construction
/// (std::invalid_argument naming the field). Sizes of the parameter fields must equal
/// the model's num_parameters(), those of the joint fields its joint count: for a model
/// with N = kDynamicJoints (ChainModel<kDynamicJoints>) the joint fields start empty,
/// sized by Config(num_parameters, dof) or resize_joints(dof).
template <class Model, int M>
struct TaskControllerConfig : adaptation::LawOptions<JointTermVector<Model::N>> {
  static constexpr int N = Model::N;
  using VecN = BoundedMatrix<N, 1, max_joints_v<N>, 1>;
  using VecM = Eigen::Matrix<double, M, 1>;
  using MatN = BoundedMatrix<N, N, max_joints_v<N>, max_joints_v<N>>;
  using ParamVector = typename Model::ParamVector;
  using ParamMatrix = typename Model::ParamMatrix;
  /// Joint terms, in the order [b_1 .. b_N, F_v,1 .. F_v,N, F_c,1 .. F_c,N].
  using JointVector = JointTermVector<N>;
  static constexpr bool kExtendedLaw =
      task_detail::has_filtered_torque_model<Model>::value || task_detail::has_torque_model<Model>::value;

  Law law = Law::proposed;
  double alpha = 20.0;                     ///< eq. (11) [1/s]
  VecN K = constant_or_empty<VecN>(10.0);  ///< gain on Z_q per joint [N m s/rad]
  /// Use the full symmetric positive definite K_matrix instead of diag(K): on an arm
  /// whose M(q) is far from diagonal (Panda, axes 1 and 3 nearly aligned) a diagonal K
  /// sized for each joint over-drives the light coupled mode in the sampled loop;
  /// K_matrix = kappa M_k(q0) scales every mode alike (V_dot keeps -Z_q^T K Z_q < 0).
  bool K_full = false;
  MatN K_matrix = identity_or_empty<MatN>();
  RhoMode rho_mode = RhoMode::constant;
  double rho = 0.0;                        ///< constant robust gain [N m]
  double xi_f0 = 0.0, xi_f1 = 0.0, xi_t = 0.0;  ///< eq. (33) bounds
  RobustMode robust_mode = RobustMode::boundary_layer;
  double boundary_layer = 0.05;            ///< eps [rad/s]
  ParamMatrix Gamma;                       ///< adaptation gain, symmetric positive definite (P x P)
  ParamVector P_hat0;                      ///< initial estimate of the unknown parameters
  bool projection = false;                 ///< clip P_hat to [P_min, P_max] after each update
  ParamVector P_min, P_max;
  bool torque_limit = false;               ///< clip tau to [-tau_max, tau_max]
  VecN tau_max = constant_or_empty<VecN>(1e3);  ///< [N m]
  bool freeze_adaptation_when_saturated = false;
  double dt = 1e-3;                        ///< controller period [s]
  double singular_threshold = 0.05;        ///< w0: manipulability below which J^+ is damped
  double damping = 0.05;                   ///< lambda at w = 0
  double input_limit = 1e6;                ///< any |input| above this is a range fault
  VecM Kp = VecM::Constant(400.0);         ///< pd_gravity: task stiffness
  VecM Kd = VecM::Constant(40.0);          ///< pd_gravity: task damping
  FaultPolicy fault_policy = FaultPolicy::gravity;  ///< safe torque of a faulted step (rac/fault_policy.hpp)
  VecN fault_damping = constant_or_empty<VecN>(2.0);  ///< D of -D qd in the gravity and hold policies [N m s/rad]
  double fault_hold_time = 0.05;                    ///< hold: the last good torque is held this long [s]
  double posture_gain = 0.0;               ///< k_0 of the null-space posture term [1/s] (N > M)
  VecN q_posture = zero_or_empty<VecN>();  ///< posture the null space is pulled towards
  /// Null-space excitation (N > M): the posture reference moves as
  /// q_posture + posture_amplitude .* sin(posture_omega_i t + posture_phase_i), t = k dt
  /// counted by the controller from reset(); J (I - J^+ J) = 0 keeps it out of the task
  /// while it turns the tip, which is what lets a payload's centre of mass be seen.
  VecN posture_amplitude = zero_or_empty<VecN>();  ///< [rad]
  VecN posture_omega = zero_or_empty<VecN>();      ///< [rad/s] per joint
  VecN posture_phase = zero_or_empty<VecN>();      ///< [rad]
  /// Physically consistent rigid body (header): first index of its 10 parameters in
  /// P_hat, or -1 (none). The body is consistent_offset + P_hat[block, block + 10).
  int consistent_block = -1;
  adaptation::ConsistentMode consistent_mode = adaptation::ConsistentMode::bregman;
  double consistent_gain = 1.0;  ///< bregman: gamma of the block (its Gamma entries unused); projected: Gamma's block
  adaptation::RigidBodyPrior consistent_prior;         ///< mass interval, CoM box of the whole body
  Eigen::Matrix<double, 10, 1> consistent_offset = Eigen::Matrix<double, 10, 1>::Zero();  ///< pi_0
  // The regressor form and the adaptive law beyond the gradient (header; kExtendedLaw
  // models): the base adaptation::LawOptions<JointVector> (rac/adaptation/options.hpp).

  explicit TaskControllerConfig(int num_parameters = ParamVector::RowsAtCompileTime > 0
                                                         ? int(ParamVector::RowsAtCompileTime)
                                                         : 0) {
    resize_parameters(num_parameters);
  }
  /// The same configuration for another joint-count type of the model (e.g. a fixed-N
  /// configuration for ChainModel<kDynamicJoints>): every field copied (Eigen's sizes convert;
  /// the target's bounds must hold the source's sizes).
  template <class OtherModel>
  explicit TaskControllerConfig(const TaskControllerConfig<OtherModel, M>& o)
      : adaptation::LawOptions<JointVector>(o.law_options()), law(o.law), alpha(o.alpha), K(o.K), K_full(o.K_full),
        K_matrix(o.K_matrix), rho_mode(o.rho_mode),
        rho(o.rho), xi_f0(o.xi_f0), xi_f1(o.xi_f1), xi_t(o.xi_t), robust_mode(o.robust_mode),
        boundary_layer(o.boundary_layer), Gamma(o.Gamma), P_hat0(o.P_hat0), projection(o.projection),
        P_min(o.P_min), P_max(o.P_max), torque_limit(o.torque_limit), tau_max(o.tau_max),
        freeze_adaptation_when_saturated(o.freeze_adaptation_when_saturated), dt(o.dt),
        singular_threshold(o.singular_threshold), damping(o.damping), input_limit(o.input_limit), Kp(o.Kp),
        Kd(o.Kd), fault_policy(o.fault_policy), fault_damping(o.fault_damping), fault_hold_time(o.fault_hold_time),
        posture_gain(o.posture_gain), q_posture(o.q_posture), posture_amplitude(o.posture_amplitude),
        posture_omega(o.posture_omega), posture_phase(o.posture_phase), consistent_block(o.consistent_block),
        consistent_mode(o.consistent_mode), consistent_gain(o.consistent_gain),
        consistent_prior(o.consistent_prior), consistent_offset(o.consistent_offset) {}
  /// P parameters and `dof` joints (the joint fields at their defaults): the constructor
  /// for N = kDynamicJoints; for a fixed N, dof must be N (std::invalid_argument).
  TaskControllerConfig(int num_parameters, int dof) {
    resize_parameters(num_parameters);
    resize_joints(dof);
  }
  /// Size every joint field to `dof` joints at its default (K 10, K_matrix I, tau_max
  /// 1e3, fault_damping 2, posture fields 0, Gamma_joint 0, joint_max 10). Throws
  /// std::invalid_argument unless 1 <= dof <= kMaxJoints (and dof == N for a fixed N).
  void resize_joints(int dof) {
    if (N == kDynamicJoints ? !(dof >= 1 && dof <= kMaxJoints) : dof != N)
      throw std::invalid_argument("TaskControllerConfig: dof must be " +
                                  (N == kDynamicJoints ? "1 .. kMaxJoints = " + std::to_string(kMaxJoints)
                                                       : "N = " + std::to_string(N)) +
                                  " (got " + std::to_string(dof) + ")");
    K = VecN::Constant(dof, 10.0);
    K_matrix = MatN::Identity(dof, dof);
    tau_max = VecN::Constant(dof, 1e3);
    fault_damping = VecN::Constant(dof, 2.0);
    q_posture = VecN::Zero(dof);
    posture_amplitude = VecN::Zero(dof);
    posture_omega = VecN::Zero(dof);
    posture_phase = VecN::Zero(dof);
    this->Gamma_joint = JointVector::Zero(3 * dof);
    this->joint_max = JointVector::Constant(3 * dof, 10.0);
  }
  /// The joint count the joint fields are sized for (N for a fixed N).
  int dof() const noexcept {
    if constexpr (N == kDynamicJoints)
      return static_cast<int>(K.size());
    else
      return N;
  }
  /// Size Gamma (identity), P_hat0 (0), P_min (-1e3) and P_max (1e3) for P parameters.
  void resize_parameters(int P) {
    Gamma = ParamMatrix::Identity(P, P);
    P_hat0 = ParamVector::Zero(P);
    P_min = ParamVector::Constant(P, -1e3);
    P_max = ParamVector::Constant(P, 1e3);
  }

  bool adapts() const noexcept { return law == Law::proposed || law == Law::adaptive; }
  bool uses_robust() const noexcept { return law == Law::proposed || law == Law::robust; }
  bool estimates_joint_terms() const noexcept { return (this->Gamma_joint.array() != 0.0).any(); }
  /// The composite law of rac/adaptation/ runs (instead of the gradient step) when the
  /// configuration asks for more than the gradient law: composite, joint terms, dead zone
  /// or leakage.
  bool uses_extended_law() const noexcept {
    return adapts() && this->regressor == RegressorForm::slotine_li &&
           (this->estimator == Estimator::composite || estimates_joint_terms() || this->dead_zone > 0.0 ||
            this->leakage != adaptation::Leakage::none);
  }

  void validate(int num_parameters, const std::string& w = "TaskControllerConfig.") const {
    validate(num_parameters, dof(), w);
  }
  /// The same for an arm of `dof` joints: every joint field must have that size.
  void validate(int num_parameters, int dof, const std::string& w = "TaskControllerConfig.") const {
    auto need = [&](bool ok, const std::string& name, const std::string& rule) {
      if (!ok) throw std::invalid_argument(w + name + " " + rule);
    };
    {
      const std::string ns = std::to_string(dof);
      need(N == kDynamicJoints ? (dof >= 1 && dof <= kMaxJoints) : dof == N, "dof",
           "must be " + (N == kDynamicJoints ? "1 .. kMaxJoints = " + std::to_string(kMaxJoints)
                                             : "N = " + std::to_string(N)) + " (got " + ns + ")");
      auto sized = [&](Eigen::Index size, Eigen::Index want, const char* name) {
        need(size == want, name,
             "must have " + std::to_string(want) + " entries for the arm's " + ns + " joints (got " +
                 std::to_string(size) + "; size the configuration with Config(num_parameters, dof))");
      };
      sized(K.size(), dof, "K");
      sized(K_matrix.rows(), dof, "K_matrix");
      sized(K_matrix.cols(), dof, "K_matrix");
      sized(tau_max.size(), dof, "tau_max");
      sized(fault_damping.size(), dof, "fault_damping");
      sized(q_posture.size(), dof, "q_posture");
      sized(posture_amplitude.size(), dof, "posture_amplitude");
      sized(posture_omega.size(), dof, "posture_omega");
      sized(posture_phase.size(), dof, "posture_phase");
      sized(this->Gamma_joint.size(), 3 * dof, "Gamma_joint");
      sized(this->joint_max.size(), 3 * dof, "joint_max");
    }
    const int P = num_parameters;
    const std::string ps = std::to_string(P);
    need(Gamma.rows() == P && Gamma.cols() == P, "Gamma", "must be " + ps + " x " + ps + " (the model's parameters)");
    need(P_hat0.size() == P, "P_hat0", "must have " + ps + " entries");
    need(P_min.size() == P && P_max.size() == P, "P_min/P_max", "must have " + ps + " entries");
    adaptation::validate_gains(*this, need);  // law, gains, bounds, limits, period (rac/adaptation/options.hpp)
    if (K_full) {
      need(all_finite(K_matrix) && (K_matrix - K_matrix.transpose()).cwiseAbs().maxCoeff() <=
                                       1e-12 * (1.0 + K_matrix.cwiseAbs().maxCoeff()),
           "K_matrix", "must be finite and symmetric");
      Eigen::LLT<MatN> kl(K_matrix);
      need(kl.info() == Eigen::Success, "K_matrix", "must be positive definite");
    }
    need(std::isfinite(singular_threshold) && singular_threshold > 0.0, "singular_threshold", "must be finite and > 0");
    validate_fault_policy(fault_policy, fault_damping, fault_hold_time, w.substr(0, w.size() - 1));
    need(std::isfinite(posture_gain) && posture_gain >= 0.0, "posture_gain", "must be finite and >= 0");
    need(all_finite(q_posture), "q_posture", "must be finite");
    need(all_finite(posture_amplitude) && all_finite(posture_omega) && all_finite(posture_phase),
         "posture_amplitude", "posture_omega and posture_phase must be finite");
    need(consistent_block == -1 || (consistent_block >= 0 && consistent_block + 10 <= P), "consistent_block",
         "must be -1 or the first of 10 parameters inside the " + ps + " of the model");
    if (consistent_block >= 0) {
      const int cm = static_cast<int>(consistent_mode);
      need(cm == 0 || cm == 1, "consistent_mode", "must be bregman or projected");
      need(std::isfinite(consistent_gain) && consistent_gain > 0.0, "consistent_gain", "must be finite and > 0");
      consistent_prior.validate(w + "consistent_prior.");
      need(all_finite(consistent_offset), "consistent_offset", "must be finite");
      const Eigen::Matrix<double, 10, 1> body =
          consistent_offset + P_hat0.template segment<10>(consistent_block);
      const double m = body[0];
      need(m >= consistent_prior.mass_lo && m <= consistent_prior.mass_hi, "P_hat0",
           "must give the consistent body a mass inside consistent_prior (" + std::to_string(m) + " kg)");
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(adaptation::pseudo_inertia(body), Eigen::EigenvaluesOnly);
      need(es.eigenvalues()[0] > 0.0, "consistent_offset",
           "+ P_hat0 must be a body with a positive definite pseudo-inertia (the natural gradient starts inside)");
    }
    // ---- regressor form, composite law, joint terms ----
    adaptation::validate_law_options(*this, need);  // regressor form, estimator, composite law, joint terms
    if (uses_extended_law()) {
      need(kExtendedLaw, "estimator",
           "composite adaptation, joint terms, dead_zone and leakage need a model with a filtered torque model "
           "(TwoLinkModel, ChainModel); this model offers the gradient law of eq. (36) only");
      need(consistent_block < 0, "consistent_block",
           "must be -1 with composite adaptation, joint terms, dead_zone or leakage");
      if (this->gain_update == adaptation::GainUpdate::bounded_forgetting)
        need(std::sqrt(Gamma.squaredNorm() + this->Gamma_joint.squaredNorm()) <= this->gain_bound, "gain_bound",
             "must be >= |Gamma|_F (the initial gain, joint terms included)");
    }
  }
};

/// eq. (38) on any arm model and task space. Construct (validates, may allocate
/// nothing beyond the object itself); step() is noexcept, allocation-free and
/// never returns a non-finite torque.
template <class Model, template <class> class TaskT>
class TaskController {
 public:
  using Task = TaskT<Model>;
  static constexpr int N = Model::N;  ///< joint count, or kDynamicJoints (then dof())
  static constexpr int M = Task::M;
  using Config = TaskControllerConfig<Model, M>;
  using Output = TaskControlOutput<N, M>;
  using Measurement = ArmMeasurement<N>;
  using VecN = typename Config::VecN;
  using MatN = typename Config::MatN;
  using VecM = Eigen::Matrix<double, M, 1>;
  using MatM = Eigen::Matrix<double, M, M>;
  using ParamVector = typename Model::ParamVector;
  using ParamMatrix = typename Model::ParamMatrix;
  using Regressor = typename Model::Regressor;
  using JointVector = typename Config::JointVector;
  static constexpr bool kExtendedLaw = Config::kExtendedLaw;
  static_assert(N == kDynamicJoints || M <= N, "the task dimension must not exceed the joint count");

  TaskController(const Model& model, const Config& config) : model_(model), cfg_(config) {
    if constexpr (N == kDynamicJoints) {
      n_ = model_.dof();
      if (n_ < M)
        throw std::invalid_argument("TaskController: the " + std::string(Task::name) + " task (" + std::to_string(M) +
                                    "-D) needs at least " + std::to_string(M) + " joints; the arm has " +
                                    std::to_string(n_));
    }
    const int n = dof();
    np_ = model_.num_parameters();
    cfg_.validate(np_, n);
    if (cfg_.adapts() && np_ > 0) Gamma_inv_ = cfg_.Gamma.llt().solve(ParamMatrix::Identity(np_, np_));
    else Gamma_inv_ = ParamMatrix::Zero(np_, np_);
    Gamma_diagonal_ = cfg_.Gamma.isDiagonal(0.0);
    Gamma_diag_ = cfg_.Gamma.diagonal();
    Gamma_inv_diag_ = Gamma_inv_.diagonal();
    W_ = Regressor::Zero(n, np_);
    q_safe_.setZero(n);
    qd_prev_.setZero(n);
    qdd_hat_.setZero(n);
    qdd_next_.setZero(n);
    d_hat_.setZero(3 * n);
    d_next_.setZero(3 * n);
    P_dot_ = ParamVector::Zero(np_);
    drive_ = ParamVector::Zero(np_);
    P_next_ = ParamVector::Zero(np_);
    excite_ = (cfg_.posture_amplitude.array() != 0.0).any();
    const double tf = cfg_.qdd_filter_time_constant;
    qdd_beta_ = tf > 0.0 ? cfg_.dt / (tf + cfg_.dt) : 1.0;
    extended_ = cfg_.uses_extended_law();
    adapt_ = cfg_.adapts() && np_ > 0;
    robust_ = cfg_.uses_robust();
    if constexpr (kExtendedLaw) configure_extended();
    reset();
  }

  /// Restore the initial state (P_hat = P_hat0). No allocation.
  void reset() noexcept {
    P_hat_ = cfg_.P_hat0;
    d_hat_.setZero();
    if constexpr (kExtendedLaw) {
      ext_.filt.reset();
      ext_.known.reset();
      ext_.law.reset();
      for (int& k : ext_.moving) k = 0;
    }
    qd_prev_.setZero();
    qdd_hat_.setZero();
    qdd_next_.setZero();
    have_prev_ = false;
    k_ = 0;
    fault_.reset();
    have_safe_ = false;
    q_safe_.setZero();
    out_ = blank_output();
  }

  /// The joint count: N, or the model's for N = kDynamicJoints.
  int dof() const noexcept {
    if constexpr (N == kDynamicJoints)
      return n_;
    else
      return N;
  }

  /// One control period. Returns the output (valid until the next call). `m` and `r`
  /// are an ArmMeasurement<N> and a TaskReference, or other types with their accessors
  /// (rac/task/task_types.hpp; rac::Measurement and rac::Reference for the paper's arm).
  template <class Meas = Measurement, class Ref = TaskReference>
  const Output& step(const Meas& m, const Ref& r) noexcept {
    return step_impl(m, r, [this, &m]() noexcept { model_.update(m.q, m.qd); });
  }

  /// The same period for a caller that already holds the model's state of m.q in the
  /// form its update(state, qd) overload takes (the two-link closed loop shares the
  /// plant's sin/cos: TwoLinkModel::update(const Trig&, qd)). Identical to step(m, r)
  /// when `state` is that of m.q; not read on the fault path.
  template <class Meas, class Ref, class State>
  const Output& step(const Meas& m, const Ref& r, const State& state) noexcept {
    return step_impl(m, r, [this, &m, &state]() noexcept { model_.update(state, m.qd); });
  }

 private:
  // A redundant arm (N > M) may be one at run time (N = kDynamicJoints).
  static constexpr bool kMaybeRedundant = N == kDynamicJoints || N > M;
  bool redundant() const noexcept { return dof() > M; }
  // A joint vector of the arm's size (fixed N: always).
  template <class V>
  bool has_dof(const V& v) const noexcept {
    if constexpr (N == kDynamicJoints)
      return v.size() == n_;
    else
      return true;
  }
  // The output with every joint vector of the arm's size, zero (fixed N: Output{}).
  Output blank_output() const noexcept {
    Output o{};
    if constexpr (N == kDynamicJoints) {
      for (VecN* v : {&o.tau, &o.Z_q, &o.q_dot_p, &o.q_ddot_p, &o.u_a, &o.u_r}) v->setZero(n_);
    }
    return o;
  }

  template <class Meas, class Ref, class Update>
  const Output& step_impl(const Meas& m, const Ref& r, const Update& update_model) noexcept {
    const int n = dof();
    // The clock of the posture excitation (redundant arms): every period counts, faulted or not.
    double t_now = 0.0;
    if constexpr (kMaybeRedundant) {
      if (redundant()) t_now = static_cast<double>(k_++) * cfg_.dt;
    }
    (void)t_now;
    Output& o = out_;
    o.saturated = o.projected = false;
    o.status = status::kOk;
    if (!(has_dof(m.q) && has_dof(m.qd))) return fault(m, status::kFaultRange);
    if (!inputs_fine(m, r)) return fault(m, inputs_finite(m, r) ? status::kFaultRange : status::kFaultNonFinite);

    update_model();
    // The task terms and the inverse live in this frame (registers), not in members.
    TaskTerms<M, N> tt;
    DampedInverse<M, N> inv;
    task_.evaluate(model_, m, r, cfg_.alpha, tt);
    o.e = tt.e;
    o.e_dot = tt.e_dot;

    VecN tau;
    std::uint32_t st = status::kOk;
    const bool adapt = adapt_;
    if (cfg_.law == Law::pd_gravity) {
      pd_gravity(m, tt, o, tau);
    } else {
      o.Z_x = tt.X_dot_p - tt.X_dot;  // eq. (12)
      if (inv.compute(tt.J, cfg_.singular_threshold, cfg_.damping, tt.det)) st |= status::kSingular;
      o.manipulability = inv.w;
      if constexpr (N == kDynamicJoints) {
        if (redundant())
          redundant_references(m, tt, inv, t_now, o);
        else
          square_references(tt, inv, o);
      } else if constexpr (N > M) {
        redundant_references(m, tt, inv, t_now, o);
      } else {
        square_references(tt, inv, o);
      }
      o.Z_q = o.q_dot_p - m.qd;  // eq. (16)

      VecN tau_nominal;
      model_.dynamics(o.q_dot_p, o.q_ddot_p, tau_nominal, adapt ? &W_ : nullptr);
      if (cfg_.K_full) tau = tau_nominal + cfg_.K_matrix * o.Z_q + tt.J.transpose() * o.e;
      else tau = tau_nominal + cfg_.K.cwiseProduct(o.Z_q) + tt.J.transpose() * o.e;

      if (adapt) {
        if (cfg_.regressor == RegressorForm::slotine_li) {
          o.u_a = W_ * P_hat_;
          if constexpr (kExtendedLaw) {
            if (extended_) extended_prepare(m.qd, o);  // joint terms, filtered torque model
          }
        } else {
          // Printed eq. (26): W = Y(q, qd, qdd_hat), qdd_hat a backward difference of qd,
          // optionally low-passed; the nominal part above keeps the Slotine-Li form.
          const VecN raw = have_prev_ ? VecN((m.qd - qd_prev_) / cfg_.dt) : VecN::Zero(n);
          qdd_next_ = qdd_hat_ + qdd_beta_ * (raw - qdd_hat_);
          acceleration_regressor(m.qd, qdd_next_);
          o.u_a = W_ * P_hat_;
        }
        if (!extended_) {
          drive_.noalias() = W_.transpose() * o.Z_q;  // P_hat' = Gamma drive_ (eq. 36), below
        }
        tau += o.u_a;
      } else {
        o.u_a.setZero();
      }
      if (robust_) {
        o.rho = cfg_.rho_mode == RhoMode::constant ? cfg_.rho : cfg_.xi_f0 + cfg_.xi_f1 * m.qd.norm() + cfg_.xi_t;
        const double n = o.Z_q.norm();
        // eq. (36) (u_r = 0 at Z_q = 0), or the boundary layer of docs/errata.md C6; one
        // gain times Z_q either way (no vector temporary on the torque's critical path).
        const double g = cfg_.robust_mode == RobustMode::discontinuous ? (n > 0.0 ? o.rho / n : 0.0)
                                                                        : o.rho / std::max(n, cfg_.boundary_layer);
        o.u_r = g * o.Z_q;
        tau += o.u_r;
      } else {
        o.u_r.setZero();
        o.rho = 0.0;
      }
    }

    // Check first, then clip: the torque limit must never hide a non-finite torque.
    if (!all_finite(tau)) return fault(m, status::kFaultNumerical);
    if (cfg_.torque_limit) {
      const VecN clipped = tau.cwiseMax(-cfg_.tau_max).cwiseMin(cfg_.tau_max);
      if (clipped != tau) {
        o.saturated = true;
        st |= status::kSaturated;
      }
      tau = clipped;
    }

    // The update of the estimate into P_next_ (d_next_), committed below once finite.
    const bool freeze = o.saturated && cfg_.freeze_adaptation_when_saturated;
    bool update = false, joint_terms_adapt = false;
    if constexpr (kExtendedLaw) {
      if (adapt && extended_) {
        update = joint_terms_adapt = true;
        if (extended_update(o, freeze)) {
          o.projected = true;
          st |= status::kProjected;
        }
      }
    }
    if (adapt && !extended_ && !freeze) {
      update = true;
      if (Gamma_diagonal_) {
        P_next_ = P_hat_ + cfg_.dt * Gamma_diag_.cwiseProduct(drive_);
      } else {
        P_dot_.noalias() = cfg_.Gamma * drive_;
        P_next_ = P_hat_ + cfg_.dt * P_dot_;
      }
      if (cfg_.consistent_block >= 0) {
        if (consistent_update()) {
          o.projected = true;
          st |= status::kProjected;
        }
      } else if (cfg_.projection) {
        const ParamVector c = P_next_.cwiseMax(cfg_.P_min).cwiseMin(cfg_.P_max);
        if (c != P_next_) {
          o.projected = true;
          st |= status::kProjected;
        }
        P_next_ = c;
      }
    }
    // tau was checked before the clip (a clipped finite torque stays finite).
    if (update && !(all_finite(P_next_) && (!joint_terms_adapt || all_finite(d_next_))))
      return fault(m, status::kFaultNumerical);

    o.tau = tau;
    o.status = st;
    o.V = 0.0;
    fault_.good(tau);
    if (update) P_hat_ = P_next_;
    if (joint_terms_adapt) d_hat_ = d_next_;
    if (cfg_.regressor == RegressorForm::acceleration) {
      qdd_hat_ = qdd_next_;
      qd_prev_ = m.qd;
      have_prev_ = true;
    }
    q_safe_ = m.q;
    have_safe_ = true;
    return o;
  }

 public:

  /// eq. (28) with Gamma^-1, on demand (not computed in step()):
  /// V = e'e/2 + Z_q' M Z_q / 2 + P~' Gamma^-1 P~ / 2 (the last term for adaptive laws).
  double lyapunov(const VecM& e, const VecN& Z_q, const MatN& M_true, const ParamVector& P_tilde) const noexcept {
    double V = 0.5 * e.squaredNorm() + 0.5 * Z_q.dot(M_true * Z_q);
    if (cfg_.adapts() && np_ > 0) {
      if (Gamma_diagonal_) {
        V += 0.5 * P_tilde.dot(Gamma_inv_diag_.cwiseProduct(P_tilde));  // Gamma^-1 diagonal too
      } else {
        V += 0.5 * P_tilde.dot(Gamma_inv_ * P_tilde);
      }
    }
    return V;
  }

  const Output& output() const noexcept { return out_; }
  /// Record V of eq. (28) computed by the caller, who alone knows the true plant
  /// (rac::Controller with has_true_parameters), in the last output. The law ignores it.
  void record_lyapunov(double V) noexcept { out_.V = V; }
  const ParamVector& P_hat() const noexcept { return P_hat_; }
  void set_P_hat(const ParamVector& P) noexcept { P_hat_ = P; }
  /// Estimated joint terms [b, F_v, F_c] (zero unless Gamma_joint > 0).
  const JointVector& joint_terms() const noexcept { return d_hat_; }
  /// The composite law on [P_hat; joint terms] (gain, Gram matrix of the filtered
  /// regressor, last prediction error); in use when uses_adaptive_law(). kExtendedLaw models.
  const auto& adaptive_law() const noexcept {
    static_assert(kExtendedLaw, "adaptive_law(): the model has no filtered torque model");
    return ext_.law;
  }
  /// Filtered regressor W_f and filtered torque of the composite law. kExtendedLaw models.
  const auto& filtered_model() const noexcept {
    static_assert(kExtendedLaw, "filtered_model(): the model has no filtered torque model");
    return ext_.filt;
  }
  bool uses_adaptive_law() const noexcept { return extended_; }
  const Config& config() const noexcept { return cfg_; }
  const Model& model() const noexcept { return model_; }
  Model& model() noexcept { return model_; }
  int num_parameters() const noexcept { return np_; }

 private:
  template <class V>
  static bool within(const V& v, double L) noexcept {
    return (v.array().abs() <= L).all();  // false for NaN
  }
  // Only what the task reads is checked (a planar task never reads R, omega, p.z).
  static constexpr int kPd = Task::position_dim;
  template <class Meas, class Ref>
  bool inputs_fine(const Meas& m, const Ref& r) const noexcept {
    const double L = cfg_.input_limit;
    bool ok = within(m.q, L) & within(m.qd, L) & (!has_tip_position(m) || within(tip_position<kPd>(m), L)) &
              (!has_tip_velocity(m) || within(tip_velocity<kPd>(m), L)) & within(reference_position<kPd>(r), L) &
              within(reference_velocity<kPd>(r), L) & within(reference_acceleration<kPd>(r), L);
    if constexpr (Task::uses_orientation)
      ok = ok & within(r.omega, L) & within(r.omega_dot, L) & within(r.R, 1.0 + 1e-6);
    return ok;
  }
  template <class Meas, class Ref>
  static bool inputs_finite(const Meas& m, const Ref& r) noexcept {
    bool ok = all_finite(m.q) && all_finite(m.qd) && (!has_tip_position(m) || all_finite(tip_position<kPd>(m))) &&
              (!has_tip_velocity(m) || all_finite(tip_velocity<kPd>(m))) && all_finite(reference_position<kPd>(r)) &&
              all_finite(reference_velocity<kPd>(r)) && all_finite(reference_acceleration<kPd>(r));
    if constexpr (Task::uses_orientation) ok = ok && all_finite(r.R) && all_finite(r.omega) && all_finite(r.omega_dot);
    return ok;
  }

  // qd_p and qdd_p of eqs. (14)-(15) on a square arm (M = N).
  EIGEN_ALWAYS_INLINE void square_references(const TaskTerms<M, N>& tt, const DampedInverse<M, N>& inv,
                                             Output& o) const noexcept {
    o.q_dot_p = inv.Jp * tt.X_dot_p;                                   // eq. (14)
    o.q_ddot_p = inv.Jp * (tt.X_ddot_p - tt.J_dot * o.q_dot_p);       // eq. (15), docs/errata.md C1
  }
  // The same on a redundant arm (N > M): posture velocity in the null space, exact
  // derivative (header). qd_0 = qd_r + k_0 (q_r - q), d/dt qd_0 = qdd_r + k_0 (qd_r - qd),
  // q_r the posture.
  template <class Meas>
  EIGEN_ALWAYS_INLINE void redundant_references(const Meas& m, const TaskTerms<M, N>& tt,
                                                const DampedInverse<M, N>& inv, double t_now,
                                                Output& o) const noexcept {
    const int n = dof();
    VecN q_r = cfg_.q_posture, qd_r = VecN::Zero(n), qdd_r = VecN::Zero(n);
    if (excite_) {
      const double t = t_now;
      for (int i = 0; i < n; ++i) {
        const double a = cfg_.posture_amplitude[i], om = cfg_.posture_omega[i];
        const double ph = om * t + cfg_.posture_phase[i];
        q_r[i] += a * std::sin(ph);
        qd_r[i] = a * om * std::cos(ph);
        qdd_r[i] = -a * om * om * std::sin(ph);
      }
    }
    const VecN qd0 = qd_r + cfg_.posture_gain * (q_r - m.q);
    const VecM w = tt.X_dot_p - tt.J * qd0;
    o.q_dot_p = inv.Jp * w + qd0;  // eq. (14) with the null-space term
    const VecN y = tt.J_dot.transpose() * (inv.A_inv * w) + qdd_r + cfg_.posture_gain * (qd_r - m.qd);
    o.q_ddot_p = inv.Jp * (tt.X_ddot_p - tt.J_dot * o.q_dot_p) + (y - inv.Jp * (tt.J * y));
  }

  // The pd_gravity baseline: tau = J^T (Kp e + Kd e_dot) + g_k(q). Out of line, as the
  // other options below: the common step stays small enough for the compiler to inline
  // its model and inverse.
  template <class Meas>
  EIGEN_DONT_INLINE void pd_gravity(const Meas& m, const TaskTerms<M, N>& tt, Output& o, VecN& tau) noexcept {
    tau = tt.J.transpose() * (cfg_.Kp.cwiseProduct(o.e) + cfg_.Kd.cwiseProduct(o.e_dot)) +
          model_.gravity_nominal(m.q);
    o.Z_x = cfg_.alpha * o.e + o.e_dot;
    o.Z_q.setZero();
    o.q_dot_p.setZero();
    o.q_ddot_p.setZero();
    o.u_a.setZero();
    o.u_r.setZero();
    o.rho = 0.0;
  }

  // The consistent body's step (header) on P_next_ (which holds P_hat + dt P_dot) and the
  // box of the other parameters; true when the set or the box acted. Out of line.
  EIGEN_DONT_INLINE bool consistent_update() noexcept {
    const int b0 = cfg_.consistent_block;
    // pi = pi_0 + P_hat[b0 .. b0 + 10).
    Params10 pi = cfg_.consistent_offset + P_hat_.template segment<10>(b0);
    const Params10 y = drive_.template segment<10>(b0);
    bool acted = false;
    if (cfg_.consistent_mode == adaptation::ConsistentMode::bregman) {
      if (!adaptation::bregman_step(pi, y, cfg_.consistent_gain, cfg_.dt)) acted = true;
      acted |= adaptation::project_consistent(pi, cfg_.consistent_prior);
    } else {
      P_dot_ = gamma_times(drive_);
      pi += cfg_.dt * P_dot_.template segment<10>(b0);  // the gradient step with Gamma's block
      acted |= adaptation::project_consistent(pi, cfg_.consistent_prior);
    }
    P_next_.template segment<10>(b0) = pi - cfg_.consistent_offset;
    if (cfg_.projection) {
      for (int i = 0; i < np_; ++i) {
        if (i >= b0 && i < b0 + 10) continue;  // the consistent body has its own set
        const double c = std::min(std::max(P_next_[i], cfg_.P_min[i]), cfg_.P_max[i]);
        acted |= c != P_next_[i];
        P_next_[i] = c;
      }
    }
    return acted;
  }

  // W = Y(q, qd, qdd) of the printed eq. (26): the model's own form when it has one
  // (TwoLinkModel::acceleration_regressor), else Y_sl(q, qd, qd, qdd).
  template <class Mo, class = void>
  struct has_acceleration_regressor : std::false_type {};
  template <class Mo>
  struct has_acceleration_regressor<Mo, std::void_t<decltype(std::declval<const Mo&>().acceleration_regressor(
                                            std::declval<const VecN&>(), std::declval<Regressor&>()))>>
      : std::true_type {};
  EIGEN_DONT_INLINE void acceleration_regressor(const VecN& qd, const VecN& qdd) noexcept {
    if constexpr (has_acceleration_regressor<Model>::value) {
      (void)qd;
      model_.acceleration_regressor(qdd, W_);
    } else {
      VecN unused;
      model_.dynamics(qd, qdd, unused, &W_);
    }
  }

  // ---- the composite law, joint terms, dead zone, leakage (kExtendedLaw models) ----
  // The law runs on x = [P_hat; joint terms] (P + 3N values). For a model with a fixed
  // parameter vector and N the sizes are fixed; otherwise (ChainModel) bounded dynamic.
  static constexpr bool kTorqueModel = task_detail::has_torque_model<Model>::value;
  static constexpr int kP = ParamVector::RowsAtCompileTime;
  static constexpr int kMaxP = ParamVector::MaxRowsAtCompileTime;
  static constexpr int kMaxN = max_joints_v<N>;
  static constexpr int kPX = !kExtendedLaw ? 1 : (kP == Eigen::Dynamic || N == kDynamicJoints) ? Eigen::Dynamic : kP + 3 * N;
  static constexpr int kMaxPX = !kExtendedLaw ? 1 : kMaxP + 3 * kMaxN;
  using VecPX = BoundedMatrix<kPX, 1, kMaxPX, 1>;
  using MatNPX = BoundedMatrix<N, kPX, kMaxN, kMaxPX>;
  struct NoExtendedLaw {};
  struct ExtendedLaw {
    adaptation::CompositeLaw<N, kPX, kMaxN, kMaxPX> law;
    adaptation::FilteredRegressor<N, kPX, kMaxN, kMaxPX> filt;
    adaptation::FilteredRegressor<N, 1, kMaxN, 1> known;  // the nominal model's part (kTorqueModel)
    MatNPX W = zero_or_empty<MatNPX>();  // [W, joint columns at qd_p]
    MatNPX YM = zero_or_empty<MatNPX>(), Y2 = zero_or_empty<MatNPX>();
    Regressor YMu = zero_or_empty<Regressor>(), Y2u = zero_or_empty<Regressor>();
    VecN y_f = zero_or_empty<VecN>(), m_k = zero_or_empty<VecN>(), l_k = zero_or_empty<VecN>();
    VecPX x = zero_or_empty<VecPX>();
    MatNPX W_g = zero_or_empty<MatNPX>();  // W_f and y_f with the gated rows zeroed
    VecN y_g = zero_or_empty<VecN>();
    int moving[kMaxN] = {};  // periods since |qd_i| was last below the gate velocity
  };

  void configure_extended() noexcept {
    if constexpr (kExtendedLaw) {
      const int n = dof(), px = np_ + 3 * n;
      typename adaptation::CompositeLaw<N, kPX, kMaxN, kMaxPX>::Config c;
      c.Gamma.setZero(px, px);
      c.Gamma.topLeftCorner(np_, np_) = cfg_.Gamma;
      c.Gamma.bottomRightCorner(3 * n, 3 * n).diagonal() = cfg_.Gamma_joint;
      c.prediction_gain = cfg_.estimator == Estimator::composite ? cfg_.prediction_gain : 0.0;
      c.normalisation = cfg_.prediction_normalisation;
      c.gain_update = cfg_.gain_update;
      c.forgetting = cfg_.forgetting;
      c.gain_bound = cfg_.gain_bound;
      c.modification.dead_zone = cfg_.dead_zone;
      c.modification.leakage = cfg_.leakage;
      c.modification.leakage_gain = cfg_.leakage_gain;
      c.box.enabled = cfg_.projection;
      c.box.lo.resize(px);
      c.box.hi.resize(px);
      c.center.resize(px);
      c.box.lo << cfg_.P_min, -cfg_.joint_max.head(n), VecN::Zero(n), VecN::Zero(n);
      c.box.hi << cfg_.P_max, cfg_.joint_max;
      c.center << cfg_.P_hat0, JointVector::Zero(3 * n);
      ext_.law.configure(c);
      ext_.filt.configure(cfg_.prediction_bandwidth, cfg_.dt, n, px);
      ext_.known.configure(cfg_.prediction_bandwidth, cfg_.dt, n, 1);
      ext_.W.setZero(n, px);
      ext_.YM.setZero(n, px);
      ext_.Y2.setZero(n, px);
      ext_.YMu.setZero(n, np_);
      ext_.Y2u.setZero(n, np_);
      ext_.y_f.setZero(n);
      ext_.m_k.setZero(n);
      ext_.l_k.setZero(n);
      ext_.x.setZero(px);
      ext_.W_g.setZero(n, px);
      ext_.y_g.setZero(n);
    }
  }

  // The last 3N columns (the joint terms'): a fixed-size block for a fixed N.
  template <class Mt>
  static auto joint_cols(Mt& m, int n) noexcept {
    if constexpr (N == kDynamicJoints)
      return m.rightCols(3 * n);
    else
      return m.template rightCols<3 * N>();
  }
  // Joint-term columns at velocity v: [I, diag(v), diag(tanh(v / v_c))] into the last 3N
  // columns of Y (kExtendedLaw models).
  template <class Cols>
  void joint_columns(const VecN& v, Cols&& Y) const noexcept {
    const int n = dof();
    Y.setZero();
    for (int i = 0; i < n; ++i) {
      Y(i, i) = 1.0;
      Y(i, n + i) = v[i];
      Y(i, 2 * n + i) = std::tanh(v[i] / cfg_.coulomb_velocity);
    }
  }

  // Tracking regressor [W, joint columns at qd_p] (u_a gains the joint terms) and, for
  // the composite law, one sample of the filtered torque model with the torque applied
  // over the last period (out_.tau still holds it here).
  EIGEN_DONT_INLINE void extended_prepare(const VecN& qd, Output& o) noexcept {
    if constexpr (kExtendedLaw) {
      const int n = dof();
      ext_.W.leftCols(np_) = W_;
      if (cfg_.estimates_joint_terms()) {
        joint_columns(o.q_dot_p, joint_cols(ext_.W, n));
        o.u_a += joint_cols(ext_.W, n) * d_hat_;
      }
      if (cfg_.estimator == Estimator::composite) {
        MatNPX& YM = ext_.YM;
        MatNPX& Y2 = ext_.Y2;
        if constexpr (kTorqueModel) {
          model_.torque_model(qd, ext_.YMu, ext_.Y2u, ext_.m_k, ext_.l_k);
          YM.leftCols(np_) = ext_.YMu;
          Y2.leftCols(np_) = ext_.Y2u;
        } else {
          YM.leftCols(np_) = model_.momentum_regressor();
          Y2.leftCols(np_) = model_.lagrange_regressor();
        }
        if (cfg_.estimates_joint_terms()) joint_columns(qd, joint_cols(Y2, n));
        ext_.filt.update(YM, Y2, o.tau);
        if (cfg_.prediction_gate_velocity > 0.0)
          for (int i = 0; i < n; ++i)
            ext_.moving[i] = std::abs(qd[i]) >= cfg_.prediction_gate_velocity ? std::min(ext_.moving[i] + 1, 1 << 30) : 0;
        if constexpr (kTorqueModel) {
          ext_.known.update(ext_.m_k, ext_.l_k, o.tau);
          ext_.y_f = ext_.filt.tau_f() - ext_.known.W_f();
        } else {
          ext_.y_f = ext_.filt.tau_f() - ext_.filt.W_f().template leftCols<kP>() * model_.theta_known();
        }
      }
    } else {
      (void)qd;
      (void)o;
    }
  }

  // One update of [P_hat; joint terms] into P_next_, d_next_; true when the box acted.
  EIGEN_DONT_INLINE bool extended_update(const Output& o, bool freeze) noexcept {
    if constexpr (kExtendedLaw) {
      const int n = dof();
      VecPX& x = ext_.x;
      x << P_hat_, d_hat_;
      adaptation::UpdateInfo info;
      if (cfg_.prediction_gate_velocity > 0.0 && cfg_.estimator == Estimator::composite) {
        // The velocity gate (header): rows of joints that reversed within the filter's memory are zeroed.
        ext_.W_g = ext_.filt.W_f();
        ext_.y_g = ext_.y_f;
        const double hold = 5.0 / cfg_.prediction_bandwidth;
        for (int i = 0; i < n; ++i)
          if (ext_.moving[i] * cfg_.dt < hold) {
            ext_.W_g.row(i).setZero();
            ext_.y_g[i] = 0.0;
          }
        info = ext_.law.update(x, ext_.W, o.Z_q, ext_.W_g, ext_.y_g, cfg_.dt, freeze);
      } else {
        info = ext_.law.update(x, ext_.W, o.Z_q, ext_.filt.W_f(), ext_.y_f, cfg_.dt, freeze);
      }
      P_next_ = x.head(np_);
      d_next_ = x.tail(3 * n);
      return info.projected;
    } else {
      (void)o;
      (void)freeze;
      return false;
    }
  }

  ParamVector gamma_times(const ParamVector& v) const noexcept {
    if (Gamma_diagonal_) return Gamma_diag_.cwiseProduct(v);
    return cfg_.Gamma * v;
  }

  // The safe torque of a faulted step (rac/fault_policy.hpp):
  // G(theta_k + P_hat, q) - D qd by default (G of the estimate = g_k + W(q, 0, 0, 0) P_hat),
  // at the measured q when usable, else the last valid q; P_hat untouched.
  template <class Meas>
  const Output& fault(const Meas& m, std::uint32_t bit) noexcept {
    Output& o = out_;
    const double L = cfg_.input_limit;
    const int n = dof();
    const bool q_ok = has_dof(m.q) && all_finite(m.q) && within(m.q, L);
    const bool qd_ok = has_dof(m.qd) && all_finite(m.qd) && within(m.qd, L);
    const bool have_q = q_ok || have_safe_;
    const VecN q = q_ok ? VecN(m.q) : q_safe_;
    auto gravity_of = [&](bool estimated, VecN& g) noexcept {
      if (!have_q) return false;
      if (!(estimated && np_ > 0)) {
        g = model_.gravity_nominal(q);
        return true;
      }
      model_.update(q, VecN::Zero(n));
      model_.dynamics(VecN::Zero(n), VecN::Zero(n), g, &W_);
      g += W_ * P_hat_;
      g += d_hat_.template head<N>(n);  // the estimated constant joint torques b (0 unless estimated)
      return true;
    };
    VecN tau = uninitialised<VecN>(n);
    const std::uint32_t bits = fault_.safe_torque(cfg_.fault_policy, cfg_.fault_damping, cfg_.fault_hold_time, cfg_.dt,
                                                  qd_ok ? &m.qd : nullptr, cfg_.torque_limit, cfg_.tau_max,
                                                  gravity_of, tau);
    o = blank_output();
    o.tau = tau;
    o.status = bit | bits;
    o.saturated = (bits & status::kSaturated) != 0;
    return o;
  }

  Model model_;
  Task task_;
  Config cfg_;
  int n_ = N;  // joint count (N = kDynamicJoints: the model's; use dof())
  int np_ = 0;
  ParamMatrix Gamma_inv_;
  ParamVector Gamma_diag_, Gamma_inv_diag_;
  bool Gamma_diagonal_ = true;
  ParamVector P_hat_, P_dot_, P_next_, drive_;
  std::uint64_t k_ = 0;   // periods since reset() (the clock of the posture excitation)
  bool excite_ = false;
  using Params10 = Eigen::Matrix<double, 10, 1>;
  Regressor W_;
  FaultResponse<N> fault_;
  VecN q_safe_ = zero_or_empty<VecN>();
  bool have_safe_ = false;
  Output out_;
  // Acceleration form of the regressor: qdd_hat and the last qd.
  double qdd_beta_ = 1.0;
  VecN qd_prev_ = zero_or_empty<VecN>(), qdd_hat_ = zero_or_empty<VecN>(), qdd_next_ = zero_or_empty<VecN>();
  bool have_prev_ = false;
  bool adapt_ = false, robust_ = false;  // cfg_.adapts() with parameters, cfg_.uses_robust()
  // Joint terms and the composite law.
  bool extended_ = false;
  JointVector d_hat_ = zero_or_empty<JointVector>();
  JointVector d_next_ = zero_or_empty<JointVector>();  // the update's result before the finiteness check
  std::conditional_t<kExtendedLaw, ExtendedLaw, NoExtendedLaw> ext_;
};

}  // namespace rac

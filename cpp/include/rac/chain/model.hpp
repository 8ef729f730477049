// rac/chain/model.hpp: SerialChain<N>, the immutable model of an N-joint serial arm
// built from a ChainDescription (conventions in rac/chain/description.hpp), and
// ChainData<N>, the preallocated workspace every algorithm writes into (Pinocchio's
// model/data split). The model is validated once, at construction; every algorithm
// (rac/chain/*.hpp) is then noexcept and allocation-free.
//
// Joint i's pose in its parent frame at q_i (x_{i-1} = R x_i + p):
//   revolute about unit a:   R = R0 Rot(a, q_i) = R0 + sin q_i R0 S(a) + (1 - cos q_i) R0 S(a)^2,  p = p0
//   prismatic along unit a:  R = R0,  p = p0 + q_i R0 a
// with (R0, p0) = placement; R0 S(a) and R0 S(a)^2 are stored (Rodrigues' formula).
// Motion subspace in F_i: S_i = [a; 0] (revolute) or [0; a] (prismatic).
//
// Validation (std::invalid_argument naming the joint/link and the rule):
//   joint count == N (N = kDynamicJoints: 1 .. kMaxJoints); placements and tip: finite, R orthonormal with det +1 (1e-9);
//   axis finite with | |a| - 1 | <= 1e-6 (then normalised exactly); mass finite > 0;
//   the rotational inertia about the CoM, I_c = I_o - m S(c)^T S(c), positive
//   semidefinite, and the pseudo-inertia positive semidefinite (the triangle
//   inequalities I_c,xx <= I_c,yy + I_c,zz, ... : physical consistency), each to a
//   tolerance of 1e-12 (1 + tr I_o), the triangle inequalities also to
//   ChainDescription.inertia_tolerance x the largest principal moment (default 0; in [0, 1));
//   semidefinite rather than definite so that point
//   masses (the paper's two-link arm) are admitted; lower <= upper (not NaN);
//   velocity > 0, effort > 0; damping, friction finite >= 0; gravity finite.
//   Magnitudes, each axis (kMaxLength, kMaxGravity: the Python loader's rac.urdf.MAX_LENGTH
//   and MAX_GRAVITY): every placement's and the tip's translation at most 1e3 m, gravity
//   at most 1e3 m/s^2; a body's mass at most kMaxMass = 1e6 kg, its centre of mass within
//   1e3 m and its inertia entries at most 1e12 kg m^2; beyond them M and g overflow at ordinary states (a placement of
//   1e300 m is finite and gave inf in RNEA at |qd| = 40 rad/s: tests/cpp/fuzz_chain.cpp).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "rac/chain/description.hpp"
#include "rac/chain/spatial.hpp"

namespace rac {

namespace chain_detail {

inline std::string joint_where(const ChainDescription& d, std::size_t i) {
  const JointDescription& j = d.joints[i];
  return "ChainDescription.joints[" + std::to_string(i) + "] (joint '" + j.name + "', link '" + j.link + "')";
}

inline std::string num(double x) {
  std::ostringstream s;
  s.precision(17);
  s << x;
  return s.str();
}

constexpr double kMaxLength = 1e3;   ///< [m] longest placement or tip translation accepted
constexpr double kMaxGravity = 1e3;  ///< [m/s^2] largest gravity accepted
constexpr double kMaxMass = 1e6;     ///< [kg] heaviest body accepted

inline void check_transform(const Transform& T, const std::string& where) {
  if (!T.R.allFinite() || !T.p.allFinite()) throw std::invalid_argument(where + " must be finite");
  if (!(T.p.cwiseAbs().maxCoeff() <= kMaxLength))
    throw std::invalid_argument(where + ".p must be at most " + num(kMaxLength) + " m in each axis (got " +
                                num(T.p.cwiseAbs().maxCoeff()) + " m)");
  const double e = (T.R.transpose() * T.R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!(e <= 1e-9) || !(T.R.determinant() > 0.0))
    throw std::invalid_argument(where + ".R must be a rotation (orthonormal, det +1; |R^T R - 1| = " + num(e) + ")");
}

/// Physical consistency of 10 parameters (see the header comment); throws naming `where`.
/// `triangle_slack`: the triangle inequalities of the principal moments about the centre
/// of mass may fail by this fraction of the largest moment (ChainDescription.inertia_tolerance).
inline void check_inertia(const Params10& pi, const std::string& where, double triangle_slack = 0.0) {
  if (!pi.allFinite()) throw std::invalid_argument(where + ": inertia parameters must be finite");
  if (!(pi[0] > 0.0)) throw std::invalid_argument(where + ": mass must be > 0 (got " + num(pi[0]) + ")");
  if (!(pi[0] <= kMaxMass))
    throw std::invalid_argument(where + ": mass must be at most " + num(kMaxMass) + " kg (got " + num(pi[0]) + ")");
  const spatial::Inertia I = spatial::from_parameters(pi);
  const Eigen::Vector3d c = I.h / I.m;
  if (!(c.cwiseAbs().maxCoeff() <= kMaxLength))
    throw std::invalid_argument(where + ": centre of mass must lie within " + num(kMaxLength) + " m in each axis (got " +
                                num(c.cwiseAbs().maxCoeff()) + " m)");
  const double i_max = kMaxMass * kMaxLength * kMaxLength;
  if (!(pi.tail<6>().cwiseAbs().maxCoeff() <= i_max))
    throw std::invalid_argument(where + ": inertia entries must be at most " + num(i_max) + " kg m^2 (got " +
                                num(pi.tail<6>().cwiseAbs().maxCoeff()) + ")");
  const Eigen::Matrix3d Sc = spatial::skew(c);
  const Eigen::Matrix3d Ic = I.I - I.m * Sc.transpose() * Sc;
  const double tol = 1e-12 * (1.0 + std::abs(I.I.trace()));
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(Ic, Eigen::EigenvaluesOnly);
  if (!(es.eigenvalues().minCoeff() >= -tol))
    throw std::invalid_argument(where + ": rotational inertia about the centre of mass must be positive "
                                "semidefinite (smallest eigenvalue " + num(es.eigenvalues().minCoeff()) + ")");
  const Eigen::Matrix3d Sigma = 0.5 * Ic.trace() * Eigen::Matrix3d::Identity() - Ic;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> ps(Sigma, Eigen::EigenvaluesOnly);
  // lambda_min(Sigma) = (I_a + I_b - I_c) / 2 for the largest principal moment I_c
  const double slack = 0.5 * triangle_slack * std::max(es.eigenvalues().maxCoeff(), 0.0);
  if (!(ps.eigenvalues().minCoeff() >= -tol - slack))
    throw std::invalid_argument(where + ": pseudo-inertia must be positive semidefinite (the principal moments "
                                "about the centre of mass violate the triangle inequality by " +
                                num(-2.0 * ps.eigenvalues().minCoeff()) + " kg m^2, " +
                                num(-200.0 * ps.eigenvalues().minCoeff() /
                                    std::max(es.eigenvalues().maxCoeff(), 1e-300)) +
                                " % of the largest moment; accepted: " + num(100.0 * triangle_slack) +
                                " %, ChainDescription.inertia_tolerance)");
}

}  // namespace chain_detail

/// The joint count of a SerialChain<N> built from `d`: N, or for N = kDynamicJoints the
/// description's count, which must lie in 1 .. kMaxJoints. Throws std::invalid_argument.
template <int N>
inline int chain_joint_count(const ChainDescription& d) {
  const std::size_t n = d.joints.size();
  if constexpr (N == kDynamicJoints) {
    if (n < 1 || n > static_cast<std::size_t>(kMaxJoints))
      throw std::invalid_argument("ChainDescription '" + d.name + "' has " + std::to_string(n) +
                                  " moving joints; a SerialChain<kDynamicJoints> takes 1 to kMaxJoints = " +
                                  std::to_string(kMaxJoints));
    return static_cast<int>(n);
  } else {
    return N;
  }
}

/// Validate a description for an N-joint chain; returns a copy with the axes
/// normalised. Throws std::invalid_argument naming the element and the rule.
inline ChainDescription validated(const ChainDescription& d, int n_expected) {
  using namespace chain_detail;
  if (static_cast<int>(d.joints.size()) != n_expected)
    throw std::invalid_argument("ChainDescription '" + d.name + "' has " + std::to_string(d.joints.size()) +
                                " moving joints, the chain type expects N = " + std::to_string(n_expected));
  if (!std::isfinite(d.inertia_tolerance) || !(d.inertia_tolerance >= 0.0) || !(d.inertia_tolerance < 1.0))
    throw std::invalid_argument("ChainDescription.inertia_tolerance must be in [0, 1) (got " +
                                num(d.inertia_tolerance) + ")");
  ChainDescription out = d;
  for (std::size_t i = 0; i < d.joints.size(); ++i) {
    const JointDescription& j = d.joints[i];
    const std::string w = joint_where(d, i);
    if (j.type != JointType::revolute && j.type != JointType::prismatic)
      throw std::invalid_argument(w + ": type must be revolute or prismatic");
    check_transform(j.placement, w + ".placement");
    if (!j.axis.allFinite() || !(std::abs(j.axis.norm() - 1.0) <= 1e-6))
      throw std::invalid_argument(w + ".axis must be a finite unit vector (|axis| = " + num(j.axis.norm()) + ")");
    out.joints[i].axis = j.axis.normalized();
    check_inertia(j.inertia, w + ".inertia", d.inertia_tolerance);
    if (std::isnan(j.lower) || std::isnan(j.upper) || !(j.lower <= j.upper))
      throw std::invalid_argument(w + ": position limits need lower <= upper (got " + num(j.lower) + ", " +
                                  num(j.upper) + ")");
    if (!(j.velocity > 0.0)) throw std::invalid_argument(w + ".velocity limit must be > 0 (got " + num(j.velocity) + ")");
    if (!(j.effort > 0.0)) throw std::invalid_argument(w + ".effort limit must be > 0 (got " + num(j.effort) + ")");
    if (!std::isfinite(j.damping) || !(j.damping >= 0.0))
      throw std::invalid_argument(w + ".damping must be finite and >= 0 (got " + num(j.damping) + ")");
    if (!std::isfinite(j.friction) || !(j.friction >= 0.0))
      throw std::invalid_argument(w + ".friction must be finite and >= 0 (got " + num(j.friction) + ")");
  }
  check_transform(d.tip, "ChainDescription.tip");
  if (!d.gravity.allFinite()) throw std::invalid_argument("ChainDescription.gravity must be finite");
  if (!(d.gravity.cwiseAbs().maxCoeff() <= kMaxGravity))
    throw std::invalid_argument("ChainDescription.gravity must be at most " + num(kMaxGravity) +
                                " m/s^2 in each axis (got " + num(d.gravity.cwiseAbs().maxCoeff()) + ")");
  return out;
}

/// The immutable model of an N-joint serial chain (N >= 1, a compile-time constant, or
/// N = kDynamicJoints: the description's count, 1 .. kMaxJoints, rac/joint_count.hpp).
template <int N>
class SerialChain {
  static_assert(N >= 1 || N == kDynamicJoints, "a chain has at least one joint");

 public:
  static constexpr int kDof = N;                      ///< N (kDynamicJoints: see dof())
  static constexpr int kMaxDof = max_joints_v<N>;     ///< storage bound of the joint count
  static constexpr int kParams = per_joint_v<N, 10>;  ///< 10 N (kDynamicJoints: Eigen::Dynamic)
  using Vec = JointVec<N>;
  using Mat = JointMat<N>;
  using Params = ChainParams<N>;
  using Regressor = ChainRegressor<N>;
  using Jacobian = ChainJacobian<N>;

  /// Validates `d` (see the header comment); throws std::invalid_argument.
  explicit SerialChain(const ChainDescription& d) : n_(chain_joint_count<N>(d)), desc_(validated(d, n_)) {
    const int n = n_;
    theta_.setZero(10 * n);
    for (Vec* v : {&lower_, &upper_, &velocity_, &effort_, &damping_, &friction_}) v->resize(n);
    for (int i = 0; i < n; ++i) {
      const JointDescription& j = desc_.joints[static_cast<std::size_t>(i)];
      type_[i] = j.type;
      axis_[i] = j.axis;
      placement_[i] = j.placement;
      const Eigen::Matrix3d Sa = spatial::skew(j.axis);
      R0Sa_[i] = j.placement.R * Sa;
      R0Sa2_[i] = j.placement.R * Sa * Sa;
      R0a_[i] = j.placement.R * j.axis;
      theta_.template segment<10>(10 * i) = j.inertia;
      lower_[i] = j.lower;
      upper_[i] = j.upper;
      velocity_[i] = j.velocity;
      effort_[i] = j.effort;
      damping_[i] = j.damping;
      friction_[i] = j.friction;
    }
  }

  /// The joint count: N (a constant, so loops over it unroll), or the run-time count.
  int dof() const noexcept {
    if constexpr (N == kDynamicJoints)
      return n_;
    else
      return N;
  }
  const ChainDescription& description() const noexcept { return desc_; }
  const std::string& name() const noexcept { return desc_.name; }
  const std::string& joint_name(int i) const { return desc_.joints.at(static_cast<std::size_t>(i)).name; }
  const std::string& link_name(int i) const { return desc_.joints.at(static_cast<std::size_t>(i)).link; }
  std::vector<std::string> joint_names() const {
    std::vector<std::string> r;
    for (const auto& j : desc_.joints) r.push_back(j.name);
    return r;
  }
  JointType joint_type(int i) const noexcept { return type_[i]; }
  bool is_revolute(int i) const noexcept { return type_[i] == JointType::revolute; }
  const Eigen::Vector3d& axis(int i) const noexcept { return axis_[i]; }
  const Transform& placement(int i) const noexcept { return placement_[i]; }
  const Vec& lower() const noexcept { return lower_; }
  const Vec& upper() const noexcept { return upper_; }
  const Vec& velocity_limit() const noexcept { return velocity_; }
  const Vec& effort_limit() const noexcept { return effort_; }
  const Vec& damping() const noexcept { return damping_; }
  const Vec& friction() const noexcept { return friction_; }
  /// The 10N inertial parameters, link 1 first, each in the order of spatial.hpp.
  const Params& parameters() const noexcept { return theta_; }
  const Eigen::Vector3d& gravity() const noexcept { return desc_.gravity; }
  const Transform& tip() const noexcept { return desc_.tip; }

  /// A copy with other inertial parameters (validated; throws std::invalid_argument).
  SerialChain with_parameters(const Params& theta) const {
    ChainDescription d = desc_;
    for (int i = 0; i < dof(); ++i) d.joints[static_cast<std::size_t>(i)].inertia = theta.template segment<10>(10 * i);
    return SerialChain(d);
  }
  /// A copy with every mass and inertia scaled by s > 0 (centres of mass kept).
  SerialChain scaled(double s) const {
    if (!std::isfinite(s) || !(s > 0.0))
      throw std::invalid_argument("SerialChain::scaled: factor must be finite and > 0 (got " + chain_detail::num(s) + ")");
    return with_parameters(Params(s * theta_));
  }
  /// The 10N parameters with a payload added to link N: `payload` holds its 10
  /// parameters expressed in the tip frame (about the tip origin), shifted to F_N.
  Params parameters_with_payload(const Params10& payload) const {
    if (!payload.allFinite()) throw std::invalid_argument("payload: parameters must be finite");
    Params th = theta_;
    th.template segment<10>(10 * (dof() - 1)) += payload_in_last_frame(payload);
    return th;
  }
  /// A copy with a payload attached at the tip (see parameters_with_payload).
  SerialChain with_payload(const Params10& payload) const { return with_parameters(parameters_with_payload(payload)); }
  /// The payload's 10 parameters expressed in F_N (inertia shift by the tip pose).
  Params10 payload_in_last_frame(const Params10& payload) const noexcept {
    return spatial::to_parameters(spatial::inertia_to_parent(desc_.tip, spatial::from_parameters(payload)));
  }

  // Hot-path accessors (used by the algorithms).
  const Eigen::Matrix3d& R0Sa(int i) const noexcept { return R0Sa_[i]; }
  const Eigen::Matrix3d& R0Sa2(int i) const noexcept { return R0Sa2_[i]; }
  const Eigen::Vector3d& R0a(int i) const noexcept { return R0a_[i]; }

 private:
  int n_;  // joint count (declared first: desc_ is validated against it)
  ChainDescription desc_;
  std::array<JointType, kMaxDof> type_{};
  std::array<Eigen::Vector3d, kMaxDof> axis_{};
  std::array<Transform, kMaxDof> placement_{};
  std::array<Eigen::Matrix3d, kMaxDof> R0Sa_{}, R0Sa2_{};
  std::array<Eigen::Vector3d, kMaxDof> R0a_{};
  Params theta_;
  Vec lower_, upper_, velocity_, effort_, damping_, friction_;
};

/// The workspace of the algorithms for SerialChain<N>: every quantity an algorithm
/// computes lands here (no allocation after construction). ChainData<N> data(model)
/// sizes it to the model (Pinocchio's pattern); the default constructor does too for a
/// fixed N, and for N = kDynamicJoints leaves its vectors empty: every algorithm sizes
/// what it writes (an allocation-free resize of bounded storage). Fields are documented
/// by the algorithm that writes them; the ones read by users:
///   Xup[i]   pose of F_i in F_{i-1} at the last q      (forward_kinematics)
///   oMi[i]   pose of F_i in the base frame             (forward_kinematics)
///   oMtip    pose of the tip frame in the base frame   (forward_kinematics)
template <int N>
struct ChainData {
  static constexpr int kMaxDof = max_joints_v<N>;
  using Matrix6 = Eigen::Matrix<double, 6, 6>;
  ChainData() = default;
  /// Sized to `model` (fixed N: the same as the default constructor).
  explicit ChainData(const SerialChain<N>& model) { resize(model.dof()); }
  /// Size the joint vectors and matrices to n joints, zeroed (no allocation: bounded
  /// storage; fixed N: n must be N).
  void resize(int n) {
    D.setZero(n);
    u.setZero(n);
    M.setZero(n, n);
    tmp.setZero(n);
  }
  std::array<Transform, kMaxDof> Xup{};
  std::array<Transform, kMaxDof> oMi{};
  Transform oMtip;
  std::array<spatial::Motion, kMaxDof> v{}, w{}, a{};  ///< link velocity (qd), second velocity (v), acceleration
  std::array<spatial::Force, kMaxDof> f{};             ///< link forces (backward pass)
  std::array<spatial::Motion, kMaxDof> sj{};           ///< joint axes S_j expressed in the current link frame (regressor)
  std::array<spatial::Inertia, kMaxDof> Ic{};          ///< composite inertias in link frames (crba)
  // ABA
  std::array<Matrix6, kMaxDof> IA{};
  std::array<Vec6, kMaxDof> pA{}, U{};
  std::array<spatial::Motion, kMaxDof> c{};
  JointVec<N> D = zero_or_empty<JointVec<N>>(), u = zero_or_empty<JointVec<N>>();
  // CRBA + Cholesky
  JointMat<N> M = zero_or_empty<JointMat<N>>();
  Eigen::LLT<JointMat<N>> llt = identity_factor();  ///< factored from construction: copyable (below)
  JointVec<N> tmp = zero_or_empty<JointVec<N>>();

 private:
  // Eigen leaves a default-constructed LLT's status unset, and copying it (a ChainData is
  // copied with its model, e.g. into a TaskController) reads that indeterminate value:
  // undefined behaviour, which UBSan reports (fuzz_chain). The factor of an identity of
  // the storage bound's smallest size sets it, without allocation.
  static Eigen::LLT<JointMat<N>> identity_factor() {
    const int n = N == kDynamicJoints ? 1 : N;
    return Eigen::LLT<JointMat<N>>(JointMat<N>(JointMat<N>::Identity(n, n)));
  }
};

}  // namespace rac

// rac/adaptation/consistent.hpp: physically consistent adaptation of rigid-body
// parameters, on blocks of 10 (a payload, a link of a chain).
//
// Parameters of one body, in the order of rac/chain/description.hpp (Pinocchio's):
//     pi = [m, h_x, h_y, h_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz],  h = m c,
// I the rotational inertia about the body frame's origin. The pseudo-inertia
//     J(pi) = [[Sigma, h], [h^T, m]],   Sigma = tr(I)/2 1 - I = integral of x x^T dm,
// is linear in pi, and pi is physically consistent (a non-negative mass density
// exists) iff J(pi) >= 0 (Wensing, Kim & Slotine, IEEE RA-L 2017). The adjoint map
// S(y), the symmetric 4x4 with tr(S(y) J(pi)) = y^T pi for every pi, is
//     S = [[A, b], [b^T, c]],  c = y_m,  b = y_h / 2,
//     A_ii = (y_Ixx + y_Iyy + y_Izz) - y_Iii,  A_xy = -y_Ixy / 2 (and xz, yz alike).
//
// Two laws, both driven by the gradient law's drive y = W^T s (gradient.hpp):
//  - natural gradient on the log-det Bregman divergence (Lee, Wensing & Park, "Natural
//    adaptive control law for robot manipulators", 2018):
//        J_hat' = gamma J_hat S(y) J_hat.
//    With D(J || J_hat) = log det J_hat - log det J + tr(J_hat^-1 J) - 4 in the
//    Lyapunov function, dD/dt = gamma tr((J_hat - J) S(y)) = -gamma y^T pi~: the
//    tracking term cancels exactly as in the gradient law, and J_hat stays positive
//    definite. Integrated on the manifold, exactly positive definite at every step:
//        J_hat <- J_hat^1/2 exp(gamma dt J_hat^1/2 S J_hat^1/2) J_hat^1/2.
//    It needs J_hat(0) > 0: start from a body with some spread (pseudo_inertia_ball).
//  - projected gradient: pi_hat += dt gamma y, then projection onto the consistent set
//    with the prior's mass interval and centre-of-mass box: c clipped to the box, m to
//    its interval, then the eigenvalues of J clipped at eps_J m (the last step makes
//    J >= 0 exactly; it can move m and c by O(eps_J)).
// Both are noexcept and allocation-free (fixed-size 4x4 eigen-decompositions).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "rac/adaptation/bounds.hpp"
#include "rac/adaptation/gradient.hpp"
#include "rac/adaptation/modifications.hpp"

namespace rac {
namespace adaptation {

using Params10 = Eigen::Matrix<double, 10, 1>;
using Mat4 = Eigen::Matrix4d;

/// J(pi) of the header.
inline Mat4 pseudo_inertia(const Params10& p) noexcept {
  Eigen::Matrix3d I;
  I << p[4], p[5], p[7], p[5], p[6], p[8], p[7], p[8], p[9];
  Mat4 J;
  J.topLeftCorner<3, 3>() = 0.5 * I.trace() * Eigen::Matrix3d::Identity() - I;
  J.topRightCorner<3, 1>() = p.segment<3>(1);
  J.bottomLeftCorner<1, 3>() = p.segment<3>(1).transpose();
  J(3, 3) = p[0];
  return J;
}

/// pi from J (inverse of pseudo_inertia; J assumed symmetric).
inline Params10 from_pseudo_inertia(const Mat4& J) noexcept {
  const Eigen::Matrix3d S = J.topLeftCorner<3, 3>();
  const Eigen::Matrix3d I = S.trace() * Eigen::Matrix3d::Identity() - S;
  Params10 p;
  p << J(3, 3), J(0, 3), J(1, 3), J(2, 3), I(0, 0), I(0, 1), I(1, 1), I(0, 2), I(1, 2), I(2, 2);
  return p;
}

/// S(y): tr(S(y) J(pi)) = y^T pi for every pi.
inline Mat4 drive_matrix(const Params10& y) noexcept {
  const double sd = y[4] + y[6] + y[9];
  Mat4 S;
  S << sd - y[4], -0.5 * y[5], -0.5 * y[7], 0.5 * y[1],  //
      -0.5 * y[5], sd - y[6], -0.5 * y[8], 0.5 * y[2],   //
      -0.5 * y[7], -0.5 * y[8], sd - y[9], 0.5 * y[3],   //
      0.5 * y[1], 0.5 * y[2], 0.5 * y[3], y[0];
  return S;
}

/// Pseudo-inertia of a uniform-density ball of mass m, centre c, radius r (J > 0 for m, r > 0).
inline Params10 pseudo_inertia_ball(double m, const Eigen::Vector3d& c, double r) noexcept {
  Mat4 J;
  J.topLeftCorner<3, 3>() = m * (c * c.transpose() + (r * r / 5.0) * Eigen::Matrix3d::Identity());
  J.topRightCorner<3, 1>() = m * c;
  J.bottomLeftCorner<1, 3>() = m * c.transpose();
  J(3, 3) = m;
  return from_pseudo_inertia(J);
}

/// Smallest eigenvalue of J(pi), relative to max(m, 1e-12): >= -tol means consistent.
inline bool is_consistent(const Params10& p, double tol = 1e-12) noexcept {
  Eigen::SelfAdjointEigenSolver<Mat4> es(pseudo_inertia(p), Eigen::EigenvaluesOnly);
  return es.eigenvalues()[0] >= -tol * std::max(std::abs(p[0]), 1.0);
}

/// One natural-gradient (log-det Bregman) step: J <- J^1/2 exp(gamma dt J^1/2 S(y) J^1/2) J^1/2.
/// Returns false (pi unchanged) if J(pi) is not positive definite.
inline bool bregman_step(Params10& p, const Params10& y, double gamma, double dt) noexcept {
  const Mat4 J = pseudo_inertia(p);
  Eigen::SelfAdjointEigenSolver<Mat4> es(J);
  const Eigen::Vector4d ev = es.eigenvalues();
  if (!(ev[0] > 0.0)) return false;
  const Mat4 R = es.eigenvectors() * ev.cwiseSqrt().asDiagonal() * es.eigenvectors().transpose();  // J^1/2
  const Mat4 A = (gamma * dt) * (R * drive_matrix(y) * R);
  Eigen::SelfAdjointEigenSolver<Mat4> ea(0.5 * (A + A.transpose()));
  const Mat4 E = ea.eigenvectors() * ea.eigenvalues().array().exp().matrix().asDiagonal() * ea.eigenvectors().transpose();
  const Mat4 Jn = R * E * R;
  p = from_pseudo_inertia(0.5 * (Jn + Jn.transpose()));
  return true;
}

/// Projection onto {c in box, m in [m_lo, m_hi], J >= eps_J m 1}. Returns true if pi moved.
inline bool project_consistent(Params10& p, const RigidBodyPrior& prior, double eps_J = 1e-6) noexcept {
  // centre of mass and mass: keep the second moment about the centre of mass
  const double m0 = std::max(p[0], 1e-12);
  const Eigen::Vector3d c0 = p.segment<3>(1) / m0;
  Mat4 J = pseudo_inertia(p);
  const double m = std::min(std::max(p[0], prior.mass_lo), prior.mass_hi);
  const Eigen::Vector3d c = c0.cwiseMax(prior.com_lo).cwiseMin(prior.com_hi);
  bool acted = false;
  if (m != p[0] || c != c0) {
    const Eigen::Matrix3d Sigma_c = J.topLeftCorner<3, 3>() - m0 * c0 * c0.transpose();
    const double ms = std::max(m, 1e-12);
    J.topLeftCorner<3, 3>() = (ms / m0) * Sigma_c + ms * c * c.transpose();
    J.topRightCorner<3, 1>() = ms * c;
    J.bottomLeftCorner<1, 3>() = ms * c.transpose();
    J(3, 3) = ms;
    acted = true;
  }
  const double floor = eps_J * std::max(J(3, 3), 1e-12);
  // Inside the set (the common case) a Cholesky of J - floor I succeeds: its smallest
  // eigenvalue exceeds the floor, nothing to clip, no eigendecomposition needed.
  const Eigen::LLT<Mat4> inside(J - floor * Mat4::Identity());
  if (inside.info() != Eigen::Success) {
    Eigen::SelfAdjointEigenSolver<Mat4> es(J);
    Eigen::Vector4d ev = es.eigenvalues();
    if (ev[0] < floor) {
      ev = ev.cwiseMax(floor);
      J = es.eigenvectors() * ev.asDiagonal() * es.eigenvectors().transpose();
      acted = true;
    }
  }
  if (acted) p = from_pseudo_inertia(0.5 * (J + J.transpose()));
  return acted;
}

enum class ConsistentMode : int {
  bregman = 0,    ///< natural gradient on the log-det divergence
  projected = 1,  ///< gradient step, then projection onto the consistent set and the prior
};

/// The consistent law on B bodies: P = 10 B parameters, regressor N x P.
template <int N, int B>
class ConsistentLaw {
 public:
  static constexpr int P = 10 * B;
  using VecP = Eigen::Matrix<double, P, 1>;
  using MatNP = Eigen::Matrix<double, N, P>;
  using VecN = Eigen::Matrix<double, N, 1>;

  struct Config {
    ConsistentMode mode = ConsistentMode::bregman;
    std::array<double, B> gamma{};           ///< per body: natural-gradient gain (bregman) or scalar Gamma (projected)
    std::array<RigidBodyPrior, B> prior{};   ///< per body: mass interval and CoM box
    bool bound_by_prior = true;              ///< bregman: also project onto the prior after the step
    RobustModification modification;         ///< dead zone on |s| (leakage is not applied)
    double eps_J = 1e-6;

    void validate(const std::string& where = "ConsistentLaw.") const {
      const int m = static_cast<int>(mode);
      if (m != 0 && m != 1) throw std::invalid_argument(where + "mode must be bregman or projected");
      for (int b = 0; b < B; ++b) {
        if (!(std::isfinite(gamma[b]) && gamma[b] >= 0.0))
          throw std::invalid_argument(where + "gamma must be finite and >= 0 (body " + std::to_string(b) + ")");
        prior[b].validate(where + "prior.");
      }
      modification.validate(where);
      if (!(std::isfinite(eps_J) && eps_J >= 0.0)) throw std::invalid_argument(where + "eps_J must be finite and >= 0");
    }
  };

  ConsistentLaw() = default;
  explicit ConsistentLaw(const Config& c) noexcept : cfg_(c) {}

  /// One period on the estimate pi_hat (B stacked blocks). The drive is y = d(|s|) W^T s.
  UpdateInfo update(VecP& pi_hat, const MatNP& W, const VecN& s, double dt, bool freeze = false) const noexcept {
    UpdateInfo info;
    if (freeze) {
      info.frozen = true;
      return info;
    }
    const double d = cfg_.modification.dead_zone_factor(s.norm());
    info.dead = d == 0.0 && cfg_.modification.dead_zone > 0.0;
    if (d == 0.0) return info;
    const VecP y = d * (W.transpose() * s);
    for (int b = 0; b < B; ++b) {
      Params10 p = pi_hat.template segment<10>(10 * b);
      const Params10 yb = y.template segment<10>(10 * b);
      if (cfg_.mode == ConsistentMode::bregman) {
        if (!bregman_step(p, yb, cfg_.gamma[b], dt)) info.projected |= project_consistent(p, cfg_.prior[b], cfg_.eps_J);
        if (cfg_.bound_by_prior) info.projected |= project_consistent(p, cfg_.prior[b], cfg_.eps_J);
      } else {
        p += (dt * cfg_.gamma[b]) * yb;
        info.projected |= project_consistent(p, cfg_.prior[b], cfg_.eps_J);
      }
      pi_hat.template segment<10>(10 * b) = p;
    }
    return info;
  }

  const Config& config() const noexcept { return cfg_; }

 private:
  Config cfg_;
};

}  // namespace adaptation
}  // namespace rac

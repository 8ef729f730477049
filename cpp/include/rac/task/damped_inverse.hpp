// rac/task/damped_inverse.hpp: the right pseudo-inverse of a task Jacobian J (M x N,
// M <= N) with damped least squares near singularities (Nakamura-Hanafusa,
// Wampler), the one rule for square and redundant arms:
//
//   w      = sqrt(det(J J^T))          (Yoshikawa's manipulability; |det J| when square)
//   A      = J J^T + lambda^2 I,       lambda^2 = 0                             if w >= w0
//                                      lambda^2 = damping^2 (1 - (w / w0)^2)    if w <  w0
//   J^+    = J^T A^-1                  (= J^-1 when square and w >= w0)
//
// lambda grows continuously from 0 at w = w0 to `damping` at w = 0, so the torque
// stays bounded and continuous through a singularity; the caller raises
// status::kSingular when damping acted. A^-1 is returned as well: the redundant
// task's null-space term needs it (rac/task/controller.hpp).
//
// The square 2 x 2 case (the paper's arm) takes the closed-form adjugate inverse with
// the caller's det J: the paper's J^-1 of eqs. (14)-(15).
#pragma once

#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "rac/joint_count.hpp"

namespace rac {

template <int M, int N>
struct DampedInverse {
  static_assert(M >= 1 && (N == kDynamicJoints || M <= N),
                "the task dimension M must be between 1 and the joint count N");
  using MatJ = JointColsMat<M, N>;
  using MatJp = JointRowsMat<N, M>;
  using MatA = Eigen::Matrix<double, M, M>;

  MatJp Jp;          ///< J^+ (N x M)
  MatA A_inv = MatA::Zero();  ///< (J J^T + lambda^2 I)^-1 (2 x 2 square case: only when damped)
  double w = 0.0;    ///< manipulability sqrt(det(J J^T)) (|det J| for 2 x 2)

  /// Compute J^+ for J. `det2` is det J, used only when M == N == 2. Returns whether damping acted
  /// (the caller raises status::kSingular).
  EIGEN_ALWAYS_INLINE bool compute(const MatJ& J, double w0, double damping, double det2 = 0.0) noexcept {
    if constexpr (M == 2 && N == 2) {
      // Closed form J^-1 = adj(J) / det J.
      w = std::abs(det2);
      if (w >= w0) {
        Jp << J(1, 1), -J(0, 1), -J(1, 0), J(0, 0);
        Jp /= det2;  // A_inv is not needed (and not written): a square arm has no null space
        return false;
      }
      const double ratio = det2 / w0;
      const double lambda2 = damping * damping * (1.0 - ratio * ratio);
      MatA A = J * J.transpose();
      A(0, 0) += lambda2;
      A(1, 1) += lambda2;
      const double inv_det_A = 1.0 / (A(0, 0) * A(1, 1) - A(0, 1) * A(1, 0));
      MatA Ainv;
      Ainv << A(1, 1), -A(0, 1), -A(1, 0), A(0, 0);
      A_inv = Ainv * inv_det_A;
      Jp = J.transpose() * A_inv;
      return true;
    } else {
      MatA A = J * J.transpose();
      Eigen::LLT<MatA> llt(A);
      double det = 0.0;
      if (llt.info() == Eigen::Success) {
        det = 1.0;
        for (int i = 0; i < M; ++i) det *= llt.matrixLLT()(i, i);
        det = det * det;
      }
      w = std::sqrt(std::max(det, 0.0));
      const bool damped = !(w >= w0);
      if (damped) {
        const double r = w / w0;
        const double lambda2 = damping * damping * (1.0 - r * r);
        A.diagonal().array() += lambda2;
        llt.compute(A);
      }
      A_inv = llt.solve(MatA::Identity());
      Jp = J.transpose() * A_inv;
      return damped;
    }
  }
};

}  // namespace rac

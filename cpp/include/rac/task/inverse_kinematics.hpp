// rac/task/inverse_kinematics.hpp: numeric inverse kinematics of the tip frame for
// configuration time (initial states of the scenarios, workspace checks of a path):
// damped Newton steps (Levenberg-Marquardt with fixed damping mu),
//   dq = J^T (J J^T + mu^2 I)^-1 e + (I - J^+ J) k (q_seed - q),   q += dq,
// with e = [p_d - p] (position) or [p_d - p; log(R_d R^T)] (pose); the null-space
// term keeps a redundant arm near the seed (dropped once |e| < 1e-4, so Newton converges). Converged when |e| < tol; then the joint
// limits are checked (each step is projected onto the limits less a margin). Not real-time (loops until convergence).
#pragma once

#include <algorithm>
#include <cmath>

#include "rac/task/chain_model.hpp"
#include "rac/task/so3.hpp"

namespace rac {

struct IkResult {
  bool ok = false;          ///< converged and within the joint limits
  bool converged = false;   ///< |e| < tol
  bool within_limits = false;
  double residual = 0.0;    ///< |e| at the end [m or rad]
  int iterations = 0;
};

/// Solve for q (in/out: the seed on entry). `pose` adds the orientation R_d.
template <int N>
inline IkResult inverse_kinematics(const SerialChain<N>& model, JointVec<N>& q, const Eigen::Vector3d& p_d,
                                   const Eigen::Matrix3d* R_d = nullptr, double tol = 1e-10, int max_iter = 500,
                                   double limit_margin = 0.0) {
  const int n = model.dof();
  ChainData<N> data(model);
  ChainJacobian<N> J;
  const JointVec<N> seed = q;
  IkResult r;
  const double mu2 = 1e-6;
  for (int it = 0; it < max_iter; ++it) {
    tip_jacobian(model, data, q, J);
    Eigen::Matrix<double, 6, 1> e = Eigen::Matrix<double, 6, 1>::Zero();
    e.head<3>() = p_d - data.oMtip.p;
    if (R_d) e.tail<3>() = so3::log(*R_d * data.oMtip.R.transpose());
    const int m = R_d ? 6 : 3;
    r.residual = e.head(m).norm();
    r.iterations = it;
    if (r.residual < tol) {
      r.converged = true;
      break;
    }
    const Eigen::MatrixXd Jm = J.topRows(m);
    const Eigen::MatrixXd A = Jm * Jm.transpose() + mu2 * Eigen::MatrixXd::Identity(m, m);
    const Eigen::MatrixXd Jp = Jm.transpose() * A.ldlt().solve(Eigen::MatrixXd::Identity(m, m));
    Eigen::VectorXd dq = Jp * e.head(m);
    const Eigen::VectorXd y = (r.residual > 1e-4 ? 0.1 : 0.0) * (seed - q);  // then plain Newton
    dq += y - Jp * (Jm * y);
    const double step = dq.norm();
    if (step > 0.2) dq *= 0.2 / step;  // trust region
    q += dq;
    for (int i = 0; i < n; ++i)  // projected onto the limits (less the margin)
      q[i] = std::min(std::max(q[i], model.lower()[i] + limit_margin), model.upper()[i] - limit_margin);
  }
  r.within_limits = true;
  for (int i = 0; i < n; ++i)
    r.within_limits &= q[i] >= model.lower()[i] + limit_margin - 1e-12 && q[i] <= model.upper()[i] - limit_margin + 1e-12;
  r.ok = r.converged && r.within_limits;
  return r;
}

}  // namespace rac

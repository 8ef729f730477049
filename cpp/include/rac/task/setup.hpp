// rac/task/setup.hpp: configuration-time helpers of a task scenario on any arm, with
// no more than the chain and the path (so that a C++ consumer of its own loop need not
// include the scenario factories, rac/task/scenarios.hpp, which use them):
//  - initial_configuration: the start q0 by IK so that the tip starts at p_d(0) - e0 (and
//    R_d(0) for a pose task), then the whole path walked by IK continuation; a point out
//    of reach or beyond the joint limits throws std::invalid_argument naming it (Python's
//    rac.Scenario.for_arm calls it through _core.chain_initial_configuration);
//  - box_payload: the 10 parameters of a solid box in the tip frame;
//  - effort_or_default: the URDF's effort limits, kDefaultEffort where none is stated.
// Allocates and throws; not real-time.
#pragma once

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "rac/chain/chain.hpp"
#include "rac/task/inverse_kinematics.hpp"
#include "rac/task/task_path.hpp"

namespace rac {

/// Torque limit used for a joint whose URDF states no effort limit [N m].
constexpr double kDefaultEffort = 1e3;

/// 10 parameters of a solid box of mass m, sides (a, b, c), centre c_off in the tip frame.
inline Params10 box_payload(double m, const Eigen::Vector3d& com, const Eigen::Vector3d& sides) {
  spatial::Inertia I;
  I.m = m;
  I.h = m * com;
  Eigen::Matrix3d Ic = Eigen::Matrix3d::Zero();
  Ic(0, 0) = m * (sides[1] * sides[1] + sides[2] * sides[2]) / 12.0;
  Ic(1, 1) = m * (sides[0] * sides[0] + sides[2] * sides[2]) / 12.0;
  Ic(2, 2) = m * (sides[0] * sides[0] + sides[1] * sides[1]) / 12.0;
  const Eigen::Matrix3d S = spatial::skew(com);
  I.I = Ic + m * S.transpose() * S;
  return spatial::to_parameters(I);
}

/// Effort limits with the stated default where the URDF gives none.
template <int N>
inline JointVec<N> effort_or_default(const SerialChain<N>& c) {
  JointVec<N> e = c.effort_limit();
  for (int i = 0; i < c.dof(); ++i)
    if (!std::isfinite(e[i])) e[i] = kDefaultEffort;
  return e;
}

/// Solve q0 by IK so that the tip starts at p_d(0) - e0 (and R_d(0) for a pose task),
/// then walk the whole path by IK continuation: a point out of reach or beyond the
/// joint limits throws std::invalid_argument naming the path field and the time.
template <int N>
inline JointVec<N> initial_configuration(const SerialChain<N>& arm, const TaskPath& path, const Eigen::Vector3d& e0,
                                         const JointVec<N>& seed, bool pose, const std::string& where) {
  const double margin = 0.02;  // rad from a joint limit
  JointVec<N> q = seed;
  const TaskReference r0 = path(0.0);
  IkResult res = inverse_kinematics(arm, q, Eigen::Vector3d(r0.p - e0), pose ? &r0.R : nullptr, 1e-10, 1000, margin);
  auto sci = [](double x) {
    char b[32];
    std::snprintf(b, sizeof b, "%.3g", x);
    return std::string(b);
  };
  if (!res.ok)
    throw std::invalid_argument(where + ".path: the start p_d(0) - e0 is outside the workspace (IK residual " +
                                sci(res.residual) + " after " + std::to_string(res.iterations) + " iterations" +
                                (res.within_limits ? "" : ", beyond the joint limits") + ")");
  JointVec<N> qc = q;
  const double T = 2.0 * M_PI / std::max(std::abs(path.omega), 1e-3);
  for (int k = 0; k <= 200; ++k) {
    const double t = T * k / 200.0;
    const TaskReference r = path(t);
    res = inverse_kinematics(arm, qc, r.p, pose ? &r.R : nullptr, 1e-8, 300, margin);
    if (!res.ok)
      throw std::invalid_argument(where + ".path: the point at t = " + std::to_string(t) +
                                  " s is outside the workspace (IK residual " + sci(res.residual) +
                                  (res.within_limits ? "" : ", beyond the joint limits") + ")");
  }
  return q;
}

}  // namespace rac

// rac/chain/description.hpp: the configuration-time description of a serial arm,
// the one format every loader produces (Python's URDF loader, the optional C++
// urdfdom loader, hand-written code) and SerialChain<N> is built from.
//
// Conventions (the same as Pinocchio's, so that users can cross-check):
// - Frames. Joint i's frame F_i is fixed to moving link i (the URDF child link of
//   that joint). `placement` is the pose of F_i in F_{i-1} at q_i = 0 (F_0 = the
//   base frame), with every fixed joint in between folded in. The joint then moves
//   about (revolute) or along (prismatic) the unit `axis`, given in F_i.
// - Inertia. `inertia` holds link i's 10 parameters, expressed in F_i, with every
//   body rigidly attached to it (fixed joints, locked joints, side branches) merged
//   in, in Pinocchio's `Inertia::toDynamicParameters` order:
//       [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]
//   with I the rotational inertia about the origin of F_i (I = I_c + m S(c)^T S(c)).
// - Tip. `tip` is the pose of the tip frame (the controlled frame) in F_N.
// - Gravity. `gravity` is the gravitational acceleration in the base frame
//   [m/s^2]; Pinocchio's default (0, 0, -9.81).
// - Friction. tau_friction = -damping qd - friction sign(qd) (URDF <dynamics>).
// - Limits. lower/upper [rad or m], velocity [rad/s or m/s], effort [N m or N];
//   +-infinity where the URDF gives none (the loader says which default it used).
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace rac {

/// Joint kinds a chain may contain; fixed joints are folded away by the loader.
enum class JointType : int { revolute = 0, prismatic = 1 };

/// A rigid transform: rotation R and translation p (x_parent = R x_child + p).
struct Transform {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
};

/// One moving joint and the link it carries.
struct JointDescription {
  std::string name;                           ///< joint name (error messages, Python)
  std::string link;                           ///< child link name
  JointType type = JointType::revolute;
  Transform placement;                        ///< F_i in F_{i-1} at q_i = 0
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< unit axis in F_i
  Eigen::Matrix<double, 10, 1> inertia = Eigen::Matrix<double, 10, 1>::Zero();  ///< see header comment
  double lower = -INFINITY, upper = INFINITY;  ///< position limits
  double velocity = INFINITY;                  ///< velocity limit (>= 0)
  double effort = INFINITY;                    ///< effort limit (> 0)
  double damping = 0.0;                        ///< viscous friction [N m s/rad] (>= 0)
  double friction = 0.0;                       ///< Coulomb friction [N m] (>= 0)
};

/// A serial chain from the base frame to the tip frame.
struct ChainDescription {
  std::string name;                            ///< robot name
  std::string base_link, tip_link;             ///< URDF names (informational)
  std::vector<JointDescription> joints;        ///< base to tip, moving joints only
  Transform tip;                               ///< tip frame in F_N
  Eigen::Vector3d gravity = Eigen::Vector3d(0.0, 0.0, -9.81);
  /// Slack of the physical-consistency check of every link (rac/chain/model.hpp): a body
  /// whose principal moments about its centre of mass break the triangle inequality
  /// I_a + I_b >= I_c by at most this fraction of its largest moment is accepted. 0
  /// (default): strict. Makers' URDFs are often off by a fraction of a percent (Python's
  /// rac.Arm.from_urdf accepts up to 5 % with a warning, or corrects with fix_inertia=True);
  /// in [0, 1). A negative mass or a moment below 0 is refused whatever its value.
  double inertia_tolerance = 0.0;
};

}  // namespace rac

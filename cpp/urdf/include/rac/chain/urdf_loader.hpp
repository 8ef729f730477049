// rac/chain/urdf_loader.hpp: a URDF file or string -> ChainDescription, through
// urdfdom (the optional CMake component `urdf`: find_package(rac COMPONENTS urdf),
// target rac::urdf; urdfdom from Debian liburdfdom-dev or PyPI cmeel-urdfdom +
// cmeel-urdfdom-headers). Configuration time: allocates and throws. The core
// (rac/chain/*.hpp) does not include this header and stays header-only Eigen.
//
// The rules are those of the Python loader (python/rac/urdf.py), so that both give the
// same description (tests/python/test_urdf_cpp.py compares them on Panda, UR5 and the
// two-link arm):
// - The chain is the path base_link -> tip_link. revolute, continuous (no position
//   limits) and prismatic joints move; fixed joints, and joints listed in `locked`
//   at their given value, are folded into the next placement (or into `tip`);
//   floating, planar and mimic joints in the chain are rejected.
// - Frames: F_i = the child link frame of moving joint i; placement = pose of F_i in
//   F_{i-1} at q_i = 0; axis (unit) in F_i; tip = pose of tip_link in F_N.
// - Each moving link's 10 parameters (Pinocchio's toDynamicParameters order about
//   the origin of F_i, rac/chain/description.hpp) collect every body rigidly attached
//   to it: fixed-joint children, locked joints at their value, side branches, bodies
//   below tip_link. A movable joint on such a branch must be locked; a mimic joint
//   whose master is locked follows it (value = multiplier * master + offset). The
//   base (base_link and what is rigidly attached to it) carries no parameters.
// - Errors (std::invalid_argument naming the element): what urdfdom itself rejects
//   (malformed XML, a missing link, a link with two parents, a missing <limit> on a
//   revolute or prismatic joint, an <inertial> without <inertia>: urdfdom's reason,
//   collected from its logger, is the message), a file about which urdfdom reports any
//   error although it would load the rest (it drops an <inertial> it cannot parse, a
//   mass "nan" say: the link would weigh nothing), base_link or
//   tip_link missing, a kinematic loop (a <joint> with two <parent>s, which urdfdom
//   reads by its first), tip_link not below base_link, floating/planar/mimic/zero-axis
//   joints in the chain, an unlocked movable joint on a branch, a locked joint that
//   does not exist, is fixed or is outside its limits, a negative or non-finite mass,
//   a non-zero inertia with zero mass, a rotational inertia about the centre of mass
//   that is not positive semidefinite or breaks the triangle inequality, an <inertial>
//   origin beyond 1e3 m (chain_detail::kMaxLength, each axis), a moving link
//   whose merged body has no mass, lower > upper, negative effort/velocity/damping/
//   friction, and no moving joint.
// - Known differences (tests/python/test_urdf_cpp.py fuzzes both loaders on the same
//   files): urdfdom's XML parser (tinyxml2) reads some text that is not well-formed XML
//   (a control character in a comment, a "<" in an attribute value), which the Python
//   loader refuses; urdfdom requires <inertia> in an <inertial>, effort and velocity
//   in every <limit>, and readable numbers where the Python loader reads nothing (the
//   base's <inertial>, <safety_controller>), which the Python loader takes as zero,
//   +inf or ignores. A <limit> without lower or upper reads -inf or +inf with a note,
//   as in the Python loader (urdfdom's own default is 0, which it says in its log).
// - Defaults, one sentence each in `notes` (if given): an effort or velocity limit of
//   0 reads +inf; continuous joints have limits -inf..+inf.
#pragma once

#include <cmath>
#include <algorithm>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include "rac/chain/description.hpp"
#include "rac/chain/model.hpp"

namespace rac {

namespace urdf_detail {

inline std::string num(double x) {
  std::ostringstream s;
  s.precision(17);
  s << x;
  return s.str();
}

inline Transform pose(const urdf::Pose& p) {
  double x, y, z, w;
  p.rotation.getQuaternion(x, y, z, w);
  Transform T;
  T.R = Eigen::Quaterniond(w, x, y, z).normalized().toRotationMatrix();
  T.p = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return T;
}

inline Transform compose(const Transform& A, const Transform& B) {
  Transform T;
  T.R = A.R * B.R;
  T.p = A.R * B.p + A.p;
  return T;
}

inline bool movable(const urdf::Joint& j) {
  return j.type == urdf::Joint::REVOLUTE || j.type == urdf::Joint::CONTINUOUS || j.type == urdf::Joint::PRISMATIC;
}

inline const char* type_name(const urdf::Joint& j) {
  switch (j.type) {
    case urdf::Joint::REVOLUTE: return "revolute";
    case urdf::Joint::CONTINUOUS: return "continuous";
    case urdf::Joint::PRISMATIC: return "prismatic";
    case urdf::Joint::FLOATING: return "floating";
    case urdf::Joint::PLANAR: return "planar";
    case urdf::Joint::FIXED: return "fixed";
    default: return "unknown";
  }
}

inline Eigen::Vector3d unit_axis(const urdf::Joint& j) {
  const Eigen::Vector3d a(j.axis.x, j.axis.y, j.axis.z);
  const double n = a.allFinite() ? a.norm() : 0.0;
  if (!(n > 0.0))
    throw std::invalid_argument("joint '" + j.name + "' has a zero or non-finite <axis>");
  return a / n;
}

/// Joints whose <limit> has no lower or no upper attribute: urdfdom reads 0 for it (and
/// says so in its log), the Python loader -inf or +inf with a note; the loader follows the
/// Python loader when it knows (chain_from_urdf_string/_file collect these from the log).
struct MissingLimits {
  std::set<std::string> lower, upper;
};

inline void limits_of(const urdf::Joint& j, double& lo, double& hi, const MissingLimits& missing) {
  lo = -INFINITY;
  hi = INFINITY;
  if (j.type != urdf::Joint::CONTINUOUS && j.limits) {
    if (!missing.lower.count(j.name)) lo = j.limits->lower;
    if (!missing.upper.count(j.name)) hi = j.limits->upper;
  }
}

/// The motion of a movable joint at `value` (child frame in the joint frame).
inline Transform motion(const urdf::Joint& j, double value) {
  Transform T;
  if (value == 0.0) return T;
  const Eigen::Vector3d a = unit_axis(j);
  if (j.type == urdf::Joint::PRISMATIC)
    T.p = a * value;
  else
    T.R = Eigen::AngleAxisd(value, a).toRotationMatrix();
  return T;
}

/// 10 parameters about the origin of F of a link whose frame has pose T in F.
inline Eigen::Matrix<double, 10, 1> link_parameters(const urdf::Link& link, const Transform& T) {
  Eigen::Matrix<double, 10, 1> p = Eigen::Matrix<double, 10, 1>::Zero();
  if (!link.inertial) return p;
  const urdf::Inertial& in = *link.inertial;
  const std::string where = "link '" + link.name + "'";
  const double m = in.mass;
  Eigen::Matrix3d Ic;
  Ic << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  if (!std::isfinite(m) || m < 0.0) throw std::invalid_argument(where + ": mass must be finite and >= 0 (got " + num(m) + ")");
  if (!Ic.allFinite()) throw std::invalid_argument(where + ": <inertial> has a non-finite entry");
  const double reach = std::max({std::abs(in.origin.position.x), std::abs(in.origin.position.y),
                                  std::abs(in.origin.position.z)});
  if (!(reach <= chain_detail::kMaxLength))
    throw std::invalid_argument(where + ": <inertial> origin " + num(reach) + " m from the link frame, beyond " +
                                num(chain_detail::kMaxLength) + " m");
  if (m == 0.0) {
    if (!Ic.isZero(0.0))
      throw std::invalid_argument(where + ": mass is 0 but the rotational inertia is not (a massless link must have zero inertia)");
    return p;
  }
  const Eigen::Vector3d e = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(Ic, Eigen::EigenvaluesOnly).eigenvalues();
  const double tol = 1e-12 * std::max(e.cwiseAbs().maxCoeff(), 1e-300);
  if (e[0] < -tol)
    throw std::invalid_argument(where + ": rotational inertia is not positive semi-definite (smallest principal moment " +
                                num(e[0]) + ")");
  if (e[0] + e[1] < e[2] - tol)
    throw std::invalid_argument(where + ": rotational inertia breaks the triangle inequality I1 + I2 >= I3: not a physical body");
  const Transform com = compose(T, pose(in.origin));
  const Eigen::Vector3d c = com.p;
  const Eigen::Matrix3d I = com.R * Ic * com.R.transpose() + m * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose());
  p << m, m * c[0], m * c[1], m * c[2], I(0, 0), I(0, 1), I(1, 1), I(0, 2), I(1, 2), I(2, 2);
  return p;
}

/// Refuses a model whose parent links form a loop (urdfdom reads a <joint> with two
/// <parent> elements by its first and does not look for loops; every walk below would
/// then run forever). Linear time: each link is followed up once, with no recursion.
inline void check_no_loop(const urdf::ModelInterface& model) {
  std::map<std::string, int> state;  // absent: not seen; 1: on the walk being followed; 2: reaches a root
  std::vector<std::string> walk;
  for (const auto& kv : model.links_) {
    walk.clear();
    std::string ln = kv.first;
    for (;;) {
      const auto it = state.find(ln);
      if (it != state.end()) {
        if (it->second == 1)
          throw std::invalid_argument("kinematic loop through link '" + ln + "' (a link may have one parent joint)");
        break;
      }
      state[ln] = 1;
      walk.push_back(ln);
      const urdf::LinkConstSharedPtr l = model.getLink(ln);
      if (!l || !l->parent_joint) break;
      ln = l->parent_joint->parent_link_name;
    }
    for (const std::string& w : walk) state[w] = 2;
  }
}

}  // namespace urdf_detail

namespace urdf_detail {

inline ChainDescription chain_from_model(const urdf::ModelInterface& model, const std::string& base_link,
                                         const std::string& tip_link, std::map<std::string, double> locked,
                                         const Eigen::Vector3d& gravity, std::vector<std::string>* notes,
                                         const MissingLimits& missing);

}  // namespace urdf_detail

/// The chain base_link -> tip_link of a parsed urdfdom model (rules in the header comment).
/// `locked`: joint name -> position [rad or m]; `gravity` [m/s^2] in the base_link frame;
/// `notes`, if given, receives the defaults used. Throws std::invalid_argument. (A <limit>
/// without lower or upper reads urdfdom's 0 here: only the string and file loaders see
/// urdfdom's log, where it says so.)
inline ChainDescription chain_from_urdf_model(const urdf::ModelInterface& model, const std::string& base_link,
                                              const std::string& tip_link,
                                              std::map<std::string, double> locked = {},
                                              const Eigen::Vector3d& gravity = Eigen::Vector3d(0.0, 0.0, -9.81),
                                              std::vector<std::string>* notes = nullptr) {
  return urdf_detail::chain_from_model(model, base_link, tip_link, std::move(locked), gravity, notes, {});
}

namespace urdf_detail {

inline ChainDescription chain_from_model(const urdf::ModelInterface& model, const std::string& base_link,
                                         const std::string& tip_link, std::map<std::string, double> locked,
                                         const Eigen::Vector3d& gravity, std::vector<std::string>* notes,
                                         const MissingLimits& missing) {
  using JointPtr = urdf::JointConstSharedPtr;
  const std::string robot = model.getName();
  check_no_loop(model);
  for (const auto& kv : {std::make_pair(std::string("base_link"), base_link), std::make_pair(std::string("tip_link"), tip_link)})
    if (!model.getLink(kv.second))
      throw std::invalid_argument(kv.first + " '" + kv.second + "' is not a link of robot '" + robot + "'");
  if (!gravity.allFinite()) throw std::invalid_argument("gravity must be finite");
  {  // urdfdom keeps the last parent of a link with two: a kinematic loop
    std::map<std::string, std::string> parent_of;
    for (const auto& kv : model.joints_) {
      const urdf::Joint& j = *kv.second;
      const auto it = parent_of.find(j.child_link_name);
      if (it != parent_of.end())
        throw std::invalid_argument("link '" + j.child_link_name + "' is the child of two joints ('" + it->second +
                                    "' and '" + j.name + "'): a kinematic loop, which a serial chain cannot hold");
      parent_of[j.child_link_name] = j.name;
    }
  }

  // locked joints: validated; mimic joints follow a locked master
  for (auto& kv : locked) {
    const JointPtr j = model.getJoint(kv.first);
    if (!j) throw std::invalid_argument("locked_joints: robot '" + robot + "' has no joint '" + kv.first + "'");
    if (!movable(*j))
      throw std::invalid_argument("locked_joints: joint '" + kv.first + "' is " + type_name(*j) +
                                  "; only revolute, continuous and prismatic joints can be locked");
    unit_axis(*j);  // a locked joint's axis is read too (at a lock value of 0, only here)
    double lo, hi;
    limits_of(*j, lo, hi, missing);
    if (!std::isfinite(kv.second) || !(lo <= kv.second && kv.second <= hi))
      throw std::invalid_argument("locked_joints['" + kv.first + "'] = " + num(kv.second) + " is outside the joint's limits [" +
                                  num(lo) + ", " + num(hi) + "]");
  }
  for (const auto& kv : model.joints_) {
    const urdf::Joint& j = *kv.second;
    if (j.mimic && !locked.count(j.name) && locked.count(j.mimic->joint_name) && movable(j)) {
      unit_axis(j);
      locked[j.name] = j.mimic->multiplier * locked[j.mimic->joint_name] + j.mimic->offset;
    }
  }
  auto fold = [&](const urdf::Joint& j) {
    const Transform o = pose(j.parent_to_joint_origin_transform);
    return j.type == urdf::Joint::FIXED ? o : compose(o, motion(j, locked.at(j.name)));
  };

  // the path base_link -> tip_link
  std::vector<JointPtr> path;
  for (std::string ln = tip_link; ln != base_link;) {
    const urdf::LinkConstSharedPtr link = model.getLink(ln);
    if (!link->parent_joint)
      throw std::invalid_argument("tip_link '" + tip_link + "' is not below base_link '" + base_link + "' in robot '" + robot + "'");
    path.push_back(link->parent_joint);
    ln = link->parent_joint->parent_link_name;
  }
  std::vector<JointPtr> rpath(path.rbegin(), path.rend());
  std::vector<JointPtr> moving;
  for (const JointPtr& j : rpath) {
    if (j->type == urdf::Joint::FIXED || locked.count(j->name)) continue;
    if (j->type == urdf::Joint::FLOATING || j->type == urdf::Joint::PLANAR)
      throw std::invalid_argument("joint '" + j->name + "' is " + type_name(*j) +
                                  ": only revolute, continuous, prismatic and fixed joints may lie between base_link '" +
                                  base_link + "' and tip_link '" + tip_link + "'");
    if (!movable(*j)) throw std::invalid_argument("joint '" + j->name + "' has unknown type");
    if (j->mimic)
      throw std::invalid_argument("joint '" + j->name + "' mimics joint '" + j->mimic->joint_name +
                                  "': mimic joints inside the chain are not supported (lock both, or remove the mimic tag)");
    moving.push_back(j);
  }
  if (moving.empty())
    throw std::invalid_argument("the chain from '" + base_link + "' to '" + tip_link + "' has 0 moving joints");
  std::set<std::string> moving_names;
  for (const JointPtr& j : moving) moving_names.insert(j->name);

  // bodies rigidly attached to a moving link: depth first on an explicit stack (a branch
  // may be thousands of links deep), children in file order
  auto collect = [&](const urdf::Link& root, Eigen::Matrix<double, 10, 1>& acc) {
    std::vector<std::pair<const urdf::Link*, Transform>> stack{{&root, Transform()}};
    while (!stack.empty()) {
      const auto [link, T] = stack.back();
      stack.pop_back();
      acc += link_parameters(*link, T);
      for (auto it = link->child_joints.rbegin(); it != link->child_joints.rend(); ++it) {
        const JointPtr& cj = *it;
        if (moving_names.count(cj->name)) continue;
        if (cj->type == urdf::Joint::FIXED || locked.count(cj->name)) {
          stack.emplace_back(model.getLink(cj->child_link_name).get(), compose(T, fold(*cj)));
        } else {
          throw std::invalid_argument("joint '" + cj->name + "' (" + (cj->mimic ? "mimic " : "") + type_name(*cj) +
                                      ", child of link '" + cj->parent_link_name +
                                      "') is movable and lies on a branch rigidly attached to the chain: lock it with "
                                      "locked_joints={'" + cj->name + "': value}");
        }
      }
    }
  };
  // transform from link `from` along the path to the parent frame of `until` (nullptr: to tip_link)
  auto between = [&](const std::string& from, const urdf::Joint* until) {
    Transform T;
    bool started = false;
    for (const JointPtr& pj : rpath) {
      if (!started) {
        started = pj->parent_link_name == from;
        if (!started) continue;
      }
      if (until && pj.get() == until) return T;
      T = compose(T, fold(*pj));
      if (!until && pj->child_link_name == tip_link) return T;
    }
    return T;
  };

  ChainDescription d;
  d.name = robot;
  d.base_link = base_link;
  d.tip_link = tip_link;
  d.gravity = gravity;
  std::string prev = base_link;
  for (const JointPtr& jp : moving) {
    const urdf::Joint& j = *jp;
    JointDescription jd;
    jd.name = j.name;
    jd.link = j.child_link_name;
    jd.type = j.type == urdf::Joint::PRISMATIC ? JointType::prismatic : JointType::revolute;
    jd.placement = compose(prev == j.parent_link_name ? Transform() : between(prev, &j), pose(j.parent_to_joint_origin_transform));
    jd.axis = unit_axis(j);
    limits_of(j, jd.lower, jd.upper, missing);
    if (jd.lower > jd.upper)
      throw std::invalid_argument("joint '" + j.name + "': <limit> lower " + num(jd.lower) + " > upper " + num(jd.upper));
    if (j.type == urdf::Joint::CONTINUOUS && notes)
      notes->push_back("joint '" + j.name + "' is continuous: position limits -inf..+inf");
    else if ((missing.lower.count(j.name) || missing.upper.count(j.name)) && notes)
      notes->push_back("joint '" + j.name + "' (" + type_name(j) + ") gives no position limits: -inf..+inf");
    double vel = j.limits ? j.limits->velocity : 0.0, eff = j.limits ? j.limits->effort : 0.0;
    if (std::isnan(vel) || vel < 0.0) throw std::invalid_argument("joint '" + j.name + "': <limit> velocity must be >= 0 (got " + num(vel) + ")");
    if (std::isnan(eff) || eff < 0.0) throw std::invalid_argument("joint '" + j.name + "': <limit> effort must be >= 0 (got " + num(eff) + ")");
    if (vel == 0.0) {
      vel = INFINITY;
      if (notes) notes->push_back("joint '" + j.name + "' gives no velocity limit: +inf used");
    }
    if (eff == 0.0) {
      eff = INFINITY;
      if (notes) notes->push_back("joint '" + j.name + "' gives no effort limit: +inf used");
    }
    jd.velocity = vel;
    jd.effort = eff;
    jd.damping = j.dynamics ? j.dynamics->damping : 0.0;
    jd.friction = j.dynamics ? j.dynamics->friction : 0.0;
    if (!std::isfinite(jd.damping) || jd.damping < 0.0)
      throw std::invalid_argument("joint '" + j.name + "': <dynamics> damping must be finite and >= 0 (got " + num(jd.damping) + ")");
    if (!std::isfinite(jd.friction) || jd.friction < 0.0)
      throw std::invalid_argument("joint '" + j.name + "': <dynamics> friction must be finite and >= 0 (got " + num(jd.friction) + ")");
    collect(*model.getLink(j.child_link_name), jd.inertia);
    if (!(jd.inertia[0] > 0.0))
      throw std::invalid_argument("link '" + j.child_link_name + "' (moved by joint '" + j.name +
                                  "') has no mass, counting every body rigidly attached to it: a moving link needs mass > 0");
    d.joints.push_back(jd);
    prev = j.child_link_name;
  }
  d.tip = prev == tip_link ? Transform() : between(prev, nullptr);
  if (notes) {
    std::set<std::string> on_path;
    for (const JointPtr& j : rpath) on_path.insert(j->name);
    const std::string first = moving.front()->child_link_name;
    for (const auto& kv : locked) {
      if (on_path.count(kv.first)) continue;
      bool below = false;  // is the locked joint's parent link `first` or below it?
      for (std::string ln = model.getJoint(kv.first)->parent_link_name;;) {
        if (ln == first) {
          below = true;
          break;
        }
        const urdf::LinkConstSharedPtr l = model.getLink(ln);
        if (!l || !l->parent_joint) break;
        ln = l->parent_joint->parent_link_name;
      }
      if (!below) notes->push_back("locked joint '" + kv.first + "' moves no body of the chain (it hangs on the base)");
    }
  }
  return d;
}

/// urdfdom reports through console_bridge, and some of what it reports as an error it
/// also survives: an <inertial> it cannot parse is dropped and the rest of the file
/// loaded (the link then weighs nothing). While one of these is alive, urdfdom's errors
/// are collected instead of printed (what is below an error goes to the previous
/// handler, as before); the loader refuses a file about which any error was reported,
/// with urdfdom's words. console_bridge's handler is process-wide: parses are serialised.
class UrdfdomErrors : public console_bridge::OutputHandler {
 public:
  UrdfdomErrors() : lock_(mutex()), previous_(console_bridge::getOutputHandler()),
      level_(console_bridge::getLogLevel()) {
    if (level_ > console_bridge::CONSOLE_BRIDGE_LOG_INFO) console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_INFO);
    console_bridge::useOutputHandler(this);
  }
  ~UrdfdomErrors() override {
    console_bridge::useOutputHandler(previous_);
    console_bridge::setLogLevel(level_);
  }
  UrdfdomErrors(const UrdfdomErrors&) = delete;
  UrdfdomErrors& operator=(const UrdfdomErrors&) = delete;
  void log(const std::string& text, console_bridge::LogLevel level, const char* filename, int line) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) {
      errors_ += (errors_.empty() ? "" : "; ") + text;
      return;
    }
    // "urdfdom.joint_limit: joint [NAME] has no lower, defaults to 0.000000" (INFO)
    for (const auto& [what, into] : {std::make_pair("] has no lower", &missing_.lower),
                                     std::make_pair("] has no upper", &missing_.upper)}) {
      const std::size_t end = text.find(what), begin = text.find("joint [");
      if (end != std::string::npos && begin != std::string::npos && begin + 7 <= end)
        into->insert(text.substr(begin + 7, end - begin - 7));
    }
    if (previous_ != nullptr && level >= level_) previous_->log(text, level, filename, line);
  }
  const std::string& errors() const noexcept { return errors_; }
  const MissingLimits& missing_limits() const noexcept { return missing_; }

 private:
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  std::lock_guard<std::mutex> lock_;
  console_bridge::OutputHandler* previous_;
  console_bridge::LogLevel level_;
  std::string errors_;
  MissingLimits missing_;
};

template <typename Parse>
urdf::ModelInterfaceSharedPtr parse_strictly(Parse&& parse, const std::string& what, MissingLimits& missing) {
  UrdfdomErrors errors;
  urdf::ModelInterfaceSharedPtr model = parse();
  missing = errors.missing_limits();
  if (!model)
    throw std::invalid_argument("urdfdom could not " + what + ": " +
                                (errors.errors().empty() ? std::string("no reason given") : errors.errors()));
  if (!errors.errors().empty())
    throw std::invalid_argument("urdfdom could not " + what + " as written (it would load the rest): " +
                                errors.errors());
  try {
    check_no_loop(*model);
  } catch (const std::invalid_argument&) {
    // urdfdom's links own their children (shared_ptr): a loop would never be freed
    for (auto& kv : model->links_) {
      kv.second->child_links.clear();
      kv.second->child_joints.clear();
    }
    throw;
  }
  return model;
}

}  // namespace urdf_detail

/// chain_from_urdf_model on a URDF string (urdf::parseURDF); a file about which urdfdom
/// reports any error is refused with its words.
inline ChainDescription chain_from_urdf_string(const std::string& xml, const std::string& base_link,
                                               const std::string& tip_link, std::map<std::string, double> locked = {},
                                               const Eigen::Vector3d& gravity = Eigen::Vector3d(0.0, 0.0, -9.81),
                                               std::vector<std::string>* notes = nullptr) {
  urdf_detail::MissingLimits missing;
  const urdf::ModelInterfaceSharedPtr model =
      urdf_detail::parse_strictly([&] { return urdf::parseURDF(xml); }, "parse the URDF", missing);
  return urdf_detail::chain_from_model(*model, base_link, tip_link, std::move(locked), gravity, notes, missing);
}

/// chain_from_urdf_model on a URDF file (urdf::parseURDFFile), as above.
inline ChainDescription chain_from_urdf_file(const std::string& path, const std::string& base_link,
                                             const std::string& tip_link, std::map<std::string, double> locked = {},
                                             const Eigen::Vector3d& gravity = Eigen::Vector3d(0.0, 0.0, -9.81),
                                             std::vector<std::string>* notes = nullptr) {
  urdf_detail::MissingLimits missing;
  const urdf::ModelInterfaceSharedPtr model =
      urdf_detail::parse_strictly([&] { return urdf::parseURDFFile(path); }, "read or parse '" + path + "'", missing);
  return urdf_detail::chain_from_model(*model, base_link, tip_link, std::move(locked), gravity, notes, missing);
}

}  // namespace rac

// The C++ URDF loader (rac/chain/urdf_loader.hpp, component rac::urdf over urdfdom) on
// the shipped models: Panda (fingers locked), UR5 and the paper's two-link arm, whose
// chain must equal rac's closed form (rac/dynamics.hpp) to 1e-12; and its errors, which
// name the element. Built only where urdfdom is found. (The comparison with the Python
// loader, field by field, is tests/python/test_urdf_cpp.py.)
#include <cmath>
#include <string>

#include "check.hpp"
#include "rac/chain/chain.hpp"
#include "rac/chain/urdf_loader.hpp"
#include "rac/arm_parameters.hpp"
#include "rac/dynamics.hpp"

namespace {

const std::string kRobots = RAC_ROBOTS_DIR;

bool throws_naming(const std::string& xml, const std::string& base, const std::string& tip, const std::string& what,
                   std::map<std::string, double> locked = {}) {
  try {
    rac::chain_from_urdf_string(xml, base, tip, locked);
  } catch (const std::invalid_argument& e) {
    if (std::string(e.what()).find(what) != std::string::npos) return true;
    std::fprintf(stderr, "message '%s' does not name '%s'\n", e.what(), what.c_str());
    return false;
  }
  std::fprintf(stderr, "no error for '%s'\n", what.c_str());
  return false;
}

const char* kLink = "<link name=\"%s\"><inertial><mass value=\"%s\"/><inertia ixx=\"0.1\" iyy=\"0.1\" izz=\"0.1\" "
                    "ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>";

std::string link(const std::string& name, const std::string& mass = "1") {
  char b[512];
  std::snprintf(b, sizeof b, kLink, name.c_str(), mass.c_str());
  return b;
}

std::string joint(const std::string& name, const std::string& type, const std::string& parent, const std::string& child) {
  return "<joint name=\"" + name + "\" type=\"" + type + "\"><parent link=\"" + parent + "\"/><child link=\"" + child +
         "\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"5\" velocity=\"1\"/></joint>";
}

std::string robot(const std::string& body) { return "<?xml version=\"1.0\"?><robot name=\"r\">" + body + "</robot>"; }

}  // namespace

int main() {
  // Panda: 7 joints, the hand and both fingers (mimic follows the locked master) in link 7
  {
    std::vector<std::string> notes;
    const rac::ChainDescription d = rac::chain_from_urdf_file(kRobots + "/panda.urdf", "panda_link0", "panda_link8",
                                                              {{"panda_finger_joint1", 0.0}}, {0, 0, -9.81}, &notes);
    const rac::SerialChain<7> panda(d);
    CHECK(notes.empty());
    CHECK(panda.joint_name(0) == "panda_joint1" && panda.joint_name(6) == "panda_joint7");
    double mass = 0.0;
    for (int i = 0; i < 7; ++i) mass += panda.parameters()[10 * i];
    CHECK_NEAR(mass, 4.970684 + 0.646926 + 3.228604 + 3.587895 + 1.225946 + 1.666555 + 0.735522 + 0.73 + 0.03, 1e-12);
    CHECK_NEAR(panda.placement(0).p.z(), 0.333, 1e-15);
    CHECK_NEAR(panda.tip().p.z(), 0.107, 1e-15);
    CHECK_NEAR(panda.effort_limit()[0], 87.0, 0.0);
    CHECK_NEAR(panda.damping()[6], 0.003, 0.0);
  }
  // UR5: 6 joints, base_link -> tool0
  {
    const rac::SerialChain<6> ur5(rac::chain_from_urdf_file(kRobots + "/ur5.urdf", "base_link", "tool0"));
    CHECK(ur5.joint_name(0) == "shoulder_pan_joint" && ur5.link_name(5) == "wrist_3_link");
  }
  // the two-link arm = the closed form (gravity along -y)
  {
    const rac::SerialChain<2> arm(
        rac::chain_from_urdf_file(kRobots + "/two_link.urdf", "base", "tip", {}, Eigen::Vector3d(0.0, -9.8, 0.0)));
    rac::ChainData<2> data;
    const rac::Vec5 th = rac::theta(rac::table1_arm());
    for (int k = 0; k < 50; ++k) {
      const rac::Vec2 q(0.37 * k - 7.0, 1.3 - 0.11 * k), qd(0.2 * k - 4.0, 1.0 - 0.05 * k);
      rac::JointMat<2> M, C;
      rac::crba(arm, data, q, M);
      rac::coriolis_matrix(arm, data, q, qd, C);
      const rac::JointVec<2> g = rac::gravity_torque(arm, data, q);
      const rac::Mat2 Mc = rac::mass_matrix(th, rac::trig(q)), Cc = rac::coriolis_matrix(th, rac::trig(q), qd);
      const rac::Vec2 gc = rac::gravity(th, rac::trig(q));
      CHECK_LE((M - Mc).cwiseAbs().maxCoeff(), 1e-12);
      CHECK_LE((C - Cc).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + Cc.cwiseAbs().maxCoeff()));
      CHECK_LE((g - gc).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + gc.cwiseAbs().maxCoeff()));
    }
  }
  // errors name the element
  const std::string ab = link("base") + link("a") + link("b") + joint("ja", "revolute", "base", "a");
  CHECK(throws_naming(robot(ab + joint("jb", "revolute", "a", "b")), "base", "nope", "tip_link 'nope'"));
  CHECK(throws_naming(robot(ab + joint("jb", "revolute", "a", "b")), "b", "base", "is not below base_link 'b'"));
  CHECK(throws_naming(robot(ab + joint("jb", "floating", "a", "b")), "base", "b", "joint 'jb' is floating"));
  CHECK(throws_naming(robot(ab + joint("jb", "planar", "a", "b")), "base", "b", "joint 'jb' is planar"));
  CHECK(throws_naming(robot(ab + joint("jb", "revolute", "a", "b") + joint("jloop", "revolute", "base", "b")), "base",
                      "b", "link 'b' is the child of two joints"));
  CHECK(throws_naming(robot(ab + joint("jb", "revolute", "a", "b") + link("side") + joint("js", "prismatic", "b", "side")),
                      "base", "b", "joint 'js'"));
  CHECK(throws_naming(robot(link("base") + link("a") + link("b", "-1") + joint("ja", "revolute", "base", "a") +
                            joint("jb", "revolute", "a", "b")),
                      "base", "b", "link 'b': mass must be finite and >= 0"));
  CHECK(throws_naming(robot(ab + joint("jb", "revolute", "a", "b")), "base", "b", "locked_joints: robot 'r' has no joint 'jz'",
                      {{"jz", 0.0}}));
  CHECK(throws_naming(robot(ab + joint("jb", "revolute", "a", "b")), "base", "b", "locked_joints['jb'] = 2", {{"jb", 2.0}}));
  CHECK(throws_naming(robot(ab + joint("jb", "revolute", "a", "b")), "base", "b", "has 0 moving joints",
                      {{"ja", 0.0}, {"jb", 0.0}}));
  // a joint count that does not match N: SerialChain<N> refuses it
  bool threw = false;
  try {
    rac::SerialChain<3> wrong(rac::chain_from_urdf_file(kRobots + "/ur5.urdf", "base_link", "tool0"));
  } catch (const std::invalid_argument& e) {
    threw = std::string(e.what()).find("has 6 moving joints") != std::string::npos;
  }
  CHECK(threw);
  return rac_test::finish("test_urdf_loader");
}

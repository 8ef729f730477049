// bench/bench_chain.cpp: rac's serial-chain core (rac/chain/) against Pinocchio on
// the Franka Panda (7 joints, fingers locked) and the UR5, in one run, same inputs.
//
//   rac_bench_chain [--out FILE.json] [--calls N] [--quick]
//
// Pinocchio loads example-robot-data's URDF (pinocchio::urdf::buildModel; the Panda's
// fingers are locked by buildReducedModel); the rac chain is built from that
// Pinocchio model (joint placements, axes, inertias: bench-only code, rac's core does
// not depend on Pinocchio). Before timing, the two are checked against each other on
// random states: M, rnea, aba, FK, J, Jdot qd, and rac's Y_sl against the identity
//   Y_sl(q, qd, v, a) = 1/4 [Y(q, qd + v, 0) - Y(q, qd - v, 0)] + Y(q, 0, a)
// built from Pinocchio's one-velocity regressor. Pairs timed interleaved (rounds of
// Pinocchio | rac (| rac), --rounds N, default 16; bench/report.py takes each ratio as
// the median of the per-round ratios):
//   Y_sl (one pass)          vs computeJointTorqueRegressor (one velocity, less work)
//   rnea_slotine_li          vs rnea;   rnea vs rnea
//   crba                     vs crba
//   aba, forward_dynamics_crba vs aba
//   coriolis_matrix          vs computeCoriolisMatrix;  gravity_torque vs computeGeneralizedGravity
//   tip_jacobian             vs computeFrameJacobian (LOCAL_WORLD_ALIGNED)
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/algorithm/regressor.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/rnea-derivatives.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include "harness.hpp"
#include "json_out.hpp"
#include "rac/chain/chain.hpp"

#ifndef RAC_BENCH_FLAGS
#define RAC_BENCH_FLAGS "unknown"
#endif
#ifndef RAC_PANDA_URDF
#define RAC_PANDA_URDF ""
#endif
#ifndef RAC_UR5_URDF
#define RAC_UR5_URDF ""
#endif

using rac_bench::do_not_optimize;
using rac_bench::Harness;
using rac_bench::Result;

namespace {

/// rac's description of a serial Pinocchio model (joint j's parent is j - 1).
rac::ChainDescription chain_from_pinocchio(const pinocchio::Model& m, const std::string& tip_frame) {
  rac::ChainDescription d;
  d.name = m.name;
  d.gravity = m.gravity.linear();
  pinocchio::Data data(m);
  pinocchio::forwardKinematics(m, data, pinocchio::neutral(m));
  for (pinocchio::JointIndex j = 1; j < static_cast<pinocchio::JointIndex>(m.njoints); ++j) {
    if (m.parents[j] != j - 1) throw std::runtime_error("not a serial chain at joint " + m.names[j]);
    if (m.joints[j].nq() != 1) throw std::runtime_error("joint " + m.names[j] + " has nq != 1");
    rac::JointDescription jd;
    jd.name = m.names[j];
    jd.link = m.names[j];
    jd.placement.R = m.jointPlacements[j].rotation();
    jd.placement.p = m.jointPlacements[j].translation();
    const Eigen::Matrix<double, 6, 1> S = data.joints[j].S().matrix();  // [linear; angular]
    const std::string sn = m.joints[j].shortname();
    const bool revolute = S.tail<3>().norm() > 0.5;
    jd.type = revolute ? rac::JointType::revolute : rac::JointType::prismatic;
    jd.axis = revolute ? Eigen::Vector3d(S.tail<3>()) : Eigen::Vector3d(S.head<3>());
    jd.inertia = m.inertias[j].toDynamicParameters();
    const int iq = m.joints[j].idx_q(), iv = m.joints[j].idx_v();
    jd.lower = m.lowerPositionLimit[iq];
    jd.upper = m.upperPositionLimit[iq];
    jd.velocity = m.velocityLimit[iv] > 0 ? m.velocityLimit[iv] : INFINITY;
    jd.effort = m.effortLimit[iv] > 0 ? m.effortLimit[iv] : INFINITY;
    jd.damping = m.damping[iv];
    jd.friction = m.friction[iv];
    d.joints.push_back(jd);
  }
  const auto fid = m.getFrameId(tip_frame);
  const pinocchio::Frame& f = m.frames[fid];
  if (f.parentJoint != static_cast<pinocchio::JointIndex>(m.njoints - 1))
    throw std::runtime_error("tip frame " + tip_frame + " is not on the last joint");
  d.tip.R = f.placement.rotation();
  d.tip.p = f.placement.translation();
  return d;
}

template <int N>
struct Robot {
  std::string name;
  pinocchio::Model pm;
  rac::SerialChain<N> chain;
  pinocchio::FrameIndex tip;
};

template <int N>
void run_robot(const std::string& name, const pinocchio::Model& pm, const std::string& tip_frame, Harness& h,
               std::vector<Result>& rs, long calls, long warmup, int rounds, std::string& notes) {
  using namespace rac;
  const SerialChain<N> chain(chain_from_pinocchio(pm, tip_frame));
  ChainData<N> cd;
  pinocchio::Data pd(pm);
  const pinocchio::FrameIndex tip = pm.getFrameId(tip_frame);
  const BaseParameters<N> bp(chain);

  // Agreement on random states (relative errors, max over 1000 states).
  std::mt19937 g(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto rnd = [&](double s) {
    JointVec<N> x;
    for (int i = 0; i < N; ++i) x[i] = s * u(g);
    return x;
  };
  double eM = 0, eR = 0, eSL = 0, eA = 0, eY = 0, eX = 0, eJ = 0, eB = 0;
  auto rel = [](const auto& a, const auto& b) { return (a - b).norm() / std::max(1.0, b.norm()); };
  for (int k = 0; k < 1000; ++k) {
    const JointVec<N> q = rnd(2.5), qd = rnd(2.0), v = rnd(2.0), a = rnd(2.0);
    JointMat<N> M;
    crba(chain, cd, q, M);
    pinocchio::crba(pm, pd, q);
    pd.M.template triangularView<Eigen::StrictlyLower>() = pd.M.transpose().template triangularView<Eigen::StrictlyLower>();
    eM = std::max(eM, rel(M, pd.M));
    eR = std::max(eR, rel(rnea(chain, cd, q, qd, a), pinocchio::rnea(pm, pd, q, qd, a)));
    eA = std::max(eA, rel(aba(chain, cd, q, qd, a), pinocchio::aba(pm, pd, q, qd, a)));
    ChainRegressor<N> Y;
    regressor_slotine_li(chain, cd, q, qd, v, a, Y);
    Eigen::MatrixXd Yo = 0.25 * pinocchio::computeJointTorqueRegressor(pm, pd, q, JointVec<N>(qd + v), JointVec<N>::Zero());
    Yo -= 0.25 * pinocchio::computeJointTorqueRegressor(pm, pd, q, JointVec<N>(qd - v), JointVec<N>::Zero());
    Yo += pinocchio::computeJointTorqueRegressor(pm, pd, q, JointVec<N>::Zero(), a);
    eY = std::max(eY, rel(Y, Yo));
    eSL = std::max(eSL, rel(rnea_slotine_li(chain, cd, q, qd, v, a), JointVec<N>(Yo * chain.parameters())));
    ChainJacobian<N> J;
    tip_jacobian(chain, cd, q, J);
    pinocchio::forwardKinematics(pm, pd, q, qd, JointVec<N>::Zero());
    pinocchio::updateFramePlacements(pm, pd);
    eX = std::max(eX, (tip_pose(chain, cd).p - pd.oMf[tip].translation()).norm() +
                          (tip_pose(chain, cd).R - pd.oMf[tip].rotation()).norm());
    Eigen::Matrix<double, 6, N> Jp = Eigen::Matrix<double, 6, N>::Zero();
    pinocchio::computeJointJacobians(pm, pd, q);
    pinocchio::getFrameJacobian(pm, pd, tip, pinocchio::LOCAL_WORLD_ALIGNED, Jp);
    eJ = std::max(eJ, rel(J, Jp));
    pinocchio::forwardKinematics(pm, pd, q, qd, JointVec<N>::Zero());
    const auto ac = pinocchio::getFrameClassicalAcceleration(pm, pd, tip, pinocchio::LOCAL_WORLD_ALIGNED);
    Vec6 bp6;
    bp6 << ac.linear(), ac.angular();
    eB = std::max(eB, rel(tip_bias_acceleration(chain, cd, q, qd), bp6));
  }
  char buf[600];
  std::snprintf(buf, sizeof buf,
                "%s: rac vs Pinocchio over 1000 random states (max relative): M %.1e, rnea %.1e, aba %.1e, "
                "Y_sl vs the 3-call identity %.1e, rnea_slotine_li vs it %.1e, FK %.1e, J %.1e, Jdot qd %.1e; "
                "base parameters %d of %d",
                name.c_str(), eM, eR, eA, eY, eSL, eX, eJ, eB, bp.rank(), 10 * N);
  std::printf("%s\n", buf);
  notes += std::string(notes.empty() ? "" : "; ") + buf;

  // Inputs: 1024 random states cycled; each output feeds the next input (x + 0 * out).
  std::vector<JointVec<N>> Q, QD, V, A;
  for (int k = 0; k < 1024; ++k) {
    Q.push_back(rnd(2.5));
    QD.push_back(rnd(2.0));
    V.push_back(rnd(2.0));
    A.push_back(rnd(2.0));
  }
  std::size_t i = 0;
  double fb = 0;
  JointVec<N> q;
  auto next = [&] {
    q = Q[i & 1023];
    q[0] += 0.0 * fb;
  };
  // A body (qd, v, a) -> void as a timed call: next input, body, advance.
  auto call = [&](auto& body) {
    return [&] {
      next();
      body(QD[i & 1023], V[i & 1023], A[i & 1023]);
      ++i;
    };
  };
  // Each Pinocchio call and its rac peers timed interleaved: rounds of P | R1 (| R2).
  auto pair = [&](const char* pw, auto&& pb, const char* rw, auto&& rb) {
    auto fp = call(pb);
    auto fr = call(rb);
    const auto v = h.run_interleaved({{name + "/pinocchio", pw}, {name + "/rac", rw}}, rounds, calls, warmup, {}, fp, fr);
    rs.insert(rs.end(), v.begin(), v.end());
  };
  auto triple = [&](const char* pw, auto&& pb, const char* rw, auto&& rb, const char* rw2, auto&& rb2) {
    auto fp = call(pb);
    auto fr = call(rb);
    auto fr2 = call(rb2);
    const auto v = h.run_interleaved({{name + "/pinocchio", pw}, {name + "/rac", rw}, {name + "/rac", rw2}}, rounds,
                                     calls, warmup, {}, fp, fr, fr2);
    rs.insert(rs.end(), v.begin(), v.end());
  };
  ChainRegressor<N> Y;
  JointMat<N> M, C;
  ChainJacobian<N> J;
  Eigen::Matrix<double, 6, N> Jp = Eigen::Matrix<double, 6, N>::Zero();
  pair(
      "computeJointTorqueRegressor",
      [&](const auto& qd, const auto&, const auto& a) {
        pinocchio::computeJointTorqueRegressor(pm, pd, q, qd, a);
        fb = pd.jointTorqueRegressor(0, 0);
        do_not_optimize(pd.jointTorqueRegressor);
      },
      "regressor_slotine_li",
      [&](const auto& qd, const auto& v, const auto& a) {
        regressor_slotine_li(chain, cd, q, qd, v, a, Y);
        fb = Y(0, 0);
        do_not_optimize(Y);
      });
  triple(
      "rnea",
      [&](const auto& qd, const auto&, const auto& a) {
        pinocchio::rnea(pm, pd, q, qd, a);
        fb = pd.tau[0];
        do_not_optimize(pd.tau);
      },
      "rnea_slotine_li",
      [&](const auto& qd, const auto& v, const auto& a) {
        const JointVec<N> t = rnea_slotine_li(chain, cd, q, qd, v, a);
        fb = t[0];
        do_not_optimize(t);
      },
      "rnea",
      [&](const auto& qd, const auto&, const auto& a) {
        const JointVec<N> t = rnea(chain, cd, q, qd, a);
        fb = t[0];
        do_not_optimize(t);
      });
  pair(
      "crba",
      [&](const auto&, const auto&, const auto&) {
        pinocchio::crba(pm, pd, q);
        fb = pd.M(0, 0);
        do_not_optimize(pd.M);
      },
      "crba",
      [&](const auto&, const auto&, const auto&) {
        crba(chain, cd, q, M);
        fb = M(0, 0);
        do_not_optimize(M);
      });
  triple(
      "aba",
      [&](const auto& qd, const auto&, const auto& a) {
        pinocchio::aba(pm, pd, q, qd, a);
        fb = pd.ddq[0];
        do_not_optimize(pd.ddq);
      },
      "aba",
      [&](const auto& qd, const auto&, const auto& a) {
        const JointVec<N> x = aba(chain, cd, q, qd, a);
        fb = x[0];
        do_not_optimize(x);
      },
      "forward_dynamics_crba",
      [&](const auto& qd, const auto&, const auto& a) {
        const JointVec<N> x = forward_dynamics_crba(chain, cd, q, qd, a);
        fb = x[0];
        do_not_optimize(x);
      });
  pair(
      "computeCoriolisMatrix",
      [&](const auto& qd, const auto&, const auto&) {
        pinocchio::computeCoriolisMatrix(pm, pd, q, qd);
        fb = pd.C(0, 0);
        do_not_optimize(pd.C);
      },
      "coriolis_matrix",
      [&](const auto& qd, const auto&, const auto&) {
        coriolis_matrix(chain, cd, q, qd, C);
        fb = C(0, 0);
        do_not_optimize(C);
      });
  pair(
      "computeGeneralizedGravity",
      [&](const auto&, const auto&, const auto&) {
        pinocchio::computeGeneralizedGravity(pm, pd, q);
        fb = pd.g[0];
        do_not_optimize(pd.g);
      },
      "gravity_torque",
      [&](const auto&, const auto&, const auto&) {
        const JointVec<N> t = gravity_torque(chain, cd, q);
        fb = t[0];
        do_not_optimize(t);
      });
  pair(
      "computeFrameJacobian (LWA)",
      [&](const auto&, const auto&, const auto&) {
        pinocchio::computeFrameJacobian(pm, pd, q, tip, pinocchio::LOCAL_WORLD_ALIGNED, Jp);
        fb = Jp(0, 0);
        do_not_optimize(Jp);
      },
      "tip_jacobian",
      [&](const auto&, const auto&, const auto&) {
        tip_jacobian(chain, cd, q, J);
        fb = J(0, 0);
        do_not_optimize(J);
      });
}

}  // namespace

int main(int argc, char** argv) {
  const rac_bench::Options opt = rac_bench::parse_options(argc, argv);
  if (opt.exit_code >= 0) return opt.exit_code;
  pinocchio::Model panda_full, ur5;
  pinocchio::urdf::buildModel(RAC_PANDA_URDF, panda_full);
  pinocchio::urdf::buildModel(RAC_UR5_URDF, ur5);
  std::vector<pinocchio::JointIndex> lock{panda_full.getJointId("panda_finger_joint1"),
                                          panda_full.getJointId("panda_finger_joint2")};
  const pinocchio::Model panda = pinocchio::buildReducedModel(panda_full, lock, pinocchio::neutral(panda_full));
  std::printf("Pinocchio %s: panda nq %d (fingers locked), ur5 nq %d\n", PINOCCHIO_VERSION, panda.nq, ur5.nq);
  Harness h;
  std::vector<Result> rs;
  std::string notes;
  run_robot<7>("panda", panda, "panda_link8", h, rs, opt.calls, opt.warmup, opt.rounds, notes);
  run_robot<6>("ur5", ur5, "tool0", h, rs, opt.calls, opt.warmup, opt.rounds, notes);
  if (!opt.out.empty()) {
    const std::string variant = std::string("chain vs pinocchio ") + PINOCCHIO_VERSION + "; " + notes;
    if (!rac_bench::write_json(opt.out, RAC_BENCH_FLAGS, variant, h, rs, opt.command)) return 1;
    std::printf("wrote %s\n", opt.out.c_str());
  }
  return 0;
}

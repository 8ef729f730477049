// tests/cpp/test_chain.cpp: the serial-chain algorithms (rac/chain/) checked by
// identities on random 1..7-joint chains (random axes, placements, inertias,
// revolute and prismatic mixed) and against rac's closed-form two-link model.
// Tolerances are stated at each check; the worst errors are printed.
#include <cstdio>
#include <random>

#include "check.hpp"
#include "rac/dynamics.hpp"
#include "rac/kinematics.hpp"
#include "rac/regressor.hpp"
#include "test_chain_fixtures.hpp"

using namespace rac;
using namespace rac_chain_test;

namespace {

/// vee of the skew part of A (A ~ S(w) + symmetric).
Eigen::Vector3d vee(const Eigen::Matrix3d& A) {
  return 0.5 * Eigen::Vector3d(A(2, 1) - A(1, 2), A(0, 2) - A(2, 0), A(1, 0) - A(0, 1));
}

struct Worst {
  double ident = 0, rnea = 0, christ = 0, skew = 0, jac = 0, jdot = 0, fd = 0, inv = 0, sym = 0, theta = 0,
         payload = 0, grav = 0, momentum = 0, lagrange = 0, dT = 0;
  void print(int n) const {
    std::printf("  N=%d worst: Y_M theta|M qd %.1e, Y_2 theta|g - C^T qd %.1e, Y_2 theta|g - dT/dq (differences) %.1e\n",
                n, momentum, lagrange, dT);
    std::printf(
        "  N=%d worst: Y theta|rnea_sl|Ma+Cv+g %.1e, rnea %.1e, C(x)y-C(y)x %.1e, Mdot-2C skew %.1e, J %.1e, "
        "Jdot qd %.1e, aba|crba-chol %.1e, rnea(aba) %.1e, M asym %.1e, theta-variant %.1e, payload %.1e, g %.1e\n",
        n, ident, rnea, christ, skew, jac, jdot, fd, inv, sym, theta, payload, grav);
  }
};

template <int N>
void test_random_chains(int chains, int states) {
  Worst w;
  for (int c = 0; c < chains; ++c) {
    const ChainDescription desc = random_chain(N, 1000u * N + c);
    const SerialChain<N> model(desc);
    ChainData<N> data;
    std::mt19937 g(77u + c);
    for (int k = 0; k < states; ++k) {
      const State<N> s = random_state<N>(g);
      JointMat<N> M, C, Cv, Mp, Mm, Cx;
      ChainRegressor<N> Y;
      crba(model, data, s.q, M);
      coriolis_matrix(model, data, s.q, s.qd, C);
      const JointVec<N> gq = gravity_torque(model, data, s.q);
      const JointVec<N> tsl = rnea_slotine_li(model, data, s.q, s.qd, s.v, s.a);
      regressor_slotine_li(model, data, s.q, s.qd, s.v, s.a, Y);
      const JointVec<N> ref = M * s.a + C * s.v + gq;
      w.ident = std::max({w.ident, rel_err(tsl, ref), rel_err(JointVec<N>(Y * model.parameters()), ref)});
      // the regressor's zeros: column block i touches rows <= i only
      for (int i = 0; i < N; ++i)
        for (int j = i + 1; j < N; ++j) CHECK((Y.template block<1, 10>(j, 10 * i).isZero(0.0)));
      // one-velocity RNEA is the two-velocity one at v = qd
      w.rnea = std::max(w.rnea, rel_err(rnea(model, data, s.q, s.qd, s.a),
                                        rnea_slotine_li(model, data, s.q, s.qd, s.qd, s.a)));
      w.grav = std::max(w.grav, rel_err(gq, rnea(model, data, s.q, JointVec<N>::Zero().eval(),
                                                 JointVec<N>::Zero().eval())));
      // M symmetric positive definite
      w.sym = std::max(w.sym, (M - M.transpose()).norm() / M.norm());
      Eigen::SelfAdjointEigenSolver<JointMat<N>> es(M);
      CHECK(es.eigenvalues().minCoeff() > 0.0);
      // Christoffel consistency: C(q, x) y == C(q, y) x
      coriolis_matrix(model, data, s.q, s.v, Cv);
      w.christ = std::max(w.christ, rel_err(JointVec<N>(C * s.v), JointVec<N>(Cv * s.qd)));
      // Mdot - 2C skew, Mdot by central differences along qd (truncation ~ h^2)
      const double h = 1e-5;
      crba(model, data, JointVec<N>(s.q + h * s.qd), Mp);
      crba(model, data, JointVec<N>(s.q - h * s.qd), Mm);
      const JointMat<N> Md = (Mp - Mm) / (2 * h);
      const JointMat<N> K = Md - 2 * C;
      w.skew = std::max(w.skew, (K + K.transpose()).norm() / std::max(1.0, Md.norm() + C.norm()));
      // Jacobian and Jdot qd against central differences of the kinematics
      ChainJacobian<N> J, Jp, Jm;
      tip_jacobian(model, data, s.q, J);
      const Transform T0 = tip_pose(model, data);
      ChainJacobian<N> Jfd;
      for (int j = 0; j < N; ++j) {
        JointVec<N> dq = JointVec<N>::Zero();
        dq[j] = h;
        forward_kinematics(model, data, JointVec<N>(s.q + dq));
        const Transform Tp = tip_pose(model, data);
        forward_kinematics(model, data, JointVec<N>(s.q - dq));
        const Transform Tm = tip_pose(model, data);
        Jfd.template block<3, 1>(0, j) = (Tp.p - Tm.p) / (2 * h);
        Jfd.template block<3, 1>(3, j) = vee((Tp.R - Tm.R) * T0.R.transpose()) / (2 * h);
      }
      w.jac = std::max(w.jac, (J - Jfd).norm() / std::max(1.0, J.norm()));
      const Vec6 b = tip_bias_acceleration(model, data, s.q, s.qd);
      tip_jacobian(model, data, JointVec<N>(s.q + h * s.qd), Jp);
      tip_jacobian(model, data, JointVec<N>(s.q - h * s.qd), Jm);
      const Vec6 bfd = (Jp - Jm) * s.qd / (2 * h);
      w.jdot = std::max(w.jdot, rel_err(b, bfd));
      // a frame fixed to an intermediate link: J (later columns zero) and Jdot qd by differences
      {
        const int link = (N - 1) / 2;
        Transform Tf;
        Tf.R = model.tip().R.transpose();
        Tf.p = Eigen::Vector3d(0.1, -0.2, 0.05);
        ChainJacobian<N> Jf, Jfp, Jfm, Jffd = ChainJacobian<N>::Zero();
        frame_jacobian(model, data, s.q, link, Tf, Jf);
        const Transform F0 = frame_pose(data, link, Tf);
        for (int j = 0; j < N; ++j) {
          JointVec<N> dq = JointVec<N>::Zero();
          dq[j] = h;
          forward_kinematics(model, data, JointVec<N>(s.q + dq));
          const Transform Fp = frame_pose(data, link, Tf);
          forward_kinematics(model, data, JointVec<N>(s.q - dq));
          const Transform Fm = frame_pose(data, link, Tf);
          Jffd.template block<3, 1>(0, j) = (Fp.p - Fm.p) / (2 * h);
          Jffd.template block<3, 1>(3, j) = vee((Fp.R - Fm.R) * F0.R.transpose()) / (2 * h);
        }
        w.jac = std::max(w.jac, (Jf - Jffd).norm() / std::max(1.0, Jf.norm()));
        const Vec6 bf = frame_bias_acceleration(model, data, s.q, s.qd, link, Tf);
        frame_jacobian(model, data, JointVec<N>(s.q + h * s.qd), link, Tf, Jfp);
        frame_jacobian(model, data, JointVec<N>(s.q - h * s.qd), link, Tf, Jfm);
        w.jdot = std::max(w.jdot, rel_err(bf, Vec6((Jfp - Jfm) * s.qd / (2 * h))));
      }
      // forward dynamics: ABA == CRBA + Cholesky == M^-1 (tau - h); rnea(aba(tau)) == tau
      const JointVec<N> tau = ref;
      const JointVec<N> x1 = aba(model, data, s.q, s.qd, tau);
      const JointVec<N> x2 = forward_dynamics_crba(model, data, s.q, s.qd, tau);
      const JointVec<N> x3 =
          M.llt().solve(tau - rnea(model, data, s.q, s.qd, JointVec<N>::Zero().eval()));
      w.fd = std::max({w.fd, rel_err(x1, x3), rel_err(x2, x3)});
      w.inv = std::max(w.inv, rel_err(rnea(model, data, s.q, s.qd, x1), tau));
      // the filtered torque model's regressors (momentum_regressor.hpp), on the model's
      // and on arbitrary parameters: Y_M theta = M qd, Y_2 theta = g - C^T qd, and
      // g - dT/dq with dT/dq_j = 1/2 qd^T dM/dq_j qd by central differences (h^2)
      {
        ChainRegressor<N> YM, Y2;
        momentum_regressors(model, data, s.q, s.qd, YM, Y2);
        const ChainParams<N> th0 = model.parameters();
        w.momentum = std::max(w.momentum, rel_err(JointVec<N>(YM * th0), JointVec<N>(M * s.qd)));
        w.lagrange = std::max(w.lagrange, rel_err(JointVec<N>(Y2 * th0), JointVec<N>(gq - C.transpose() * s.qd)));
        JointVec<N> dT;
        for (int j = 0; j < N; ++j) {
          JointVec<N> dq = JointVec<N>::Zero();
          dq[j] = h;
          crba(model, data, JointVec<N>(s.q + dq), Mp);
          crba(model, data, JointVec<N>(s.q - dq), Mm);
          dT[j] = 0.5 * s.qd.dot((Mp - Mm) * s.qd) / (2 * h);
        }
        w.dT = std::max(w.dT, rel_err(JointVec<N>(Y2 * th0), JointVec<N>(gq - dT)));
        const ChainParams<N> thr = ChainParams<N>::Random();
        JointMat<N> Mr, Cr;
        crba(model, data, thr, s.q, Mr);
        coriolis_matrix(model, data, thr, s.q, s.qd, Cr);
        w.momentum = std::max(w.momentum, rel_err(JointVec<N>(YM * thr), JointVec<N>(Mr * s.qd)));
        w.lagrange = std::max(w.lagrange, rel_err(JointVec<N>(Y2 * thr),
                                                  JointVec<N>(gravity_torque(model, data, thr, s.q) - Cr.transpose() * s.qd)));
        for (int i = 0; i < N; ++i)
          for (int j = i + 1; j < N; ++j)
            CHECK((YM.template block<1, 10>(j, 10 * i).isZero(0.0) && Y2.template block<1, 10>(j, 10 * i).isZero(0.0)));
      }
      // the theta variants on arbitrary (not physical) parameters equal Y theta
      const ChainParams<N> th = ChainParams<N>::Random();
      const JointVec<N> yth = Y * th;
      JointMat<N> Mt, Ct;
      crba(model, data, th, s.q, Mt);
      coriolis_matrix(model, data, th, s.q, s.qd, Ct);
      const JointVec<N> parts = Mt * s.a + Ct * s.v + gravity_torque(model, data, th, s.q);
      w.theta = std::max({w.theta, rel_err(rnea_slotine_li(model, data, th, s.q, s.qd, s.v, s.a), yth),
                          rel_err(parts, yth)});
    }
    // payload at the tip: M grows by Jt^T I6 Jt (Jt = the tip's twist in tip coordinates)
    std::mt19937 gp(5u + c);
    const Params10 pay = rand_inertia(gp);
    const SerialChain<N> loaded = model.with_payload(pay);
    ChainData<N> d2;
    for (int k = 0; k < 20; ++k) {
      const State<N> s = random_state<N>(g);
      JointMat<N> M0, M1;
      crba(model, data, s.q, M0);
      crba(loaded, d2, s.q, M1);
      ChainJacobian<N> J;
      tip_jacobian(model, data, s.q, J);
      const Eigen::Matrix3d& R = tip_pose(model, data).R;
      Eigen::Matrix<double, 6, N> Jt;
      Jt.template topRows<3>() = R.transpose() * J.template bottomRows<3>();
      Jt.template bottomRows<3>() = R.transpose() * J.template topRows<3>();
      const Eigen::Matrix<double, 6, 6> I6 = chain_detail::inertia_matrix(spatial::from_parameters(pay));
      const JointMat<N> dM = Jt.transpose() * I6 * Jt;
      w.payload = std::max(w.payload, (M1 - M0 - dM).norm() / M1.norm());
      // payload gravity: g grows by -m J_lin^T gravity at the payload's centre of mass
      const JointVec<N> g0 = gravity_torque(model, data, s.q), g1 = gravity_torque(loaded, d2, s.q);
      const Eigen::Vector3d hw = R * pay.segment<3>(1);  // m c, world axes
      const JointVec<N> dg = -(J.template topRows<3>().transpose() * (pay[0] * model.gravity())) -
                             J.template bottomRows<3>().transpose() * hw.cross(model.gravity());
      w.payload = std::max(w.payload, rel_err(JointVec<N>(g1 - g0), dg));
    }
    // scaled: every torque scales with the parameters
    const SerialChain<N> twice = model.scaled(2.0);
    const State<N> s = random_state<N>(g);
    CHECK_LE(rel_err(rnea(twice, data, s.q, s.qd, s.a), JointVec<N>(2.0 * rnea(model, data, s.q, s.qd, s.a))),
             1e-14);
  }
  w.print(N);
  CHECK_LE(w.momentum, 1e-12);
  CHECK_LE(w.lagrange, 1e-12);
  CHECK_LE(w.dT, 1e-7);
  CHECK_LE(w.ident, 1e-12);
  CHECK_LE(w.rnea, 1e-13);
  CHECK_LE(w.grav, 1e-13);
  CHECK_LE(w.sym, 0.0);
  CHECK_LE(w.christ, 1e-12);
  CHECK_LE(w.skew, 1e-8);
  CHECK_LE(w.jac, 1e-8);
  CHECK_LE(w.jdot, 1e-8);
  CHECK_LE(w.fd, 1e-10);
  CHECK_LE(w.inv, 1e-10);
  CHECK_LE(w.theta, 1e-12);
  CHECK_LE(w.payload, 1e-12);
}

/// The two-link chain equals rac's closed form (dynamics.hpp, regressor.hpp, kinematics.hpp).
void test_two_link() {
  const ArmParameters p{1.1, 0.8, 1.3, 0.7, 9.8};
  const SerialChain<2> model(two_link_chain(p));
  ChainData<2> data;
  const Vec5 th = theta(p);
  std::mt19937 g(3);
  double wM = 0, wC = 0, wG = 0, wY = 0, wX = 0, wJ = 0, wJd = 0, wR = 0;
  for (int k = 0; k < 1000; ++k) {
    const State<2> s = random_state<2>(g);
    const Trig t = trig(Vec2(s.q));
    Mat2 M, C;
    crba(model, data, s.q, M);
    coriolis_matrix(model, data, s.q, s.qd, C);
    const Vec2 gq = gravity_torque(model, data, s.q);
    wM = std::max(wM, (M - mass_matrix(th, t)).norm() / M.norm());
    wC = std::max(wC, (C - coriolis_matrix(th, t, Vec2(s.qd))).norm() / std::max(1.0, C.norm()));
    wG = std::max(wG, rel_err(gq, gravity(th, t)));
    ChainRegressor<2> Y;
    regressor_slotine_li(model, data, s.q, s.qd, s.v, s.a, Y);
    const Vec2 ref = regressor_slotine_li(t, s.qd, s.v, s.a) * th;
    wY = std::max({wY, rel_err(Vec2(Y * model.parameters()), ref),
                   rel_err(rnea_slotine_li(model, data, s.q, s.qd, s.v, s.a), ref)});
    wR = std::max(wR, rel_err(rnea(model, data, s.q, s.qd, s.a), Vec2(inverse_dynamics(th, t, s.qd, s.qd, s.a))));
    ChainJacobian<2> J;
    tip_jacobian(model, data, s.q, J);
    const Transform& T = tip_pose(model, data);
    wX = std::max(wX, (T.p.head<2>() - forward_kinematics(p.l1, p.l2, t)).norm() + std::abs(T.p[2]));
    wJ = std::max(wJ, (J.topRows<2>() - jacobian(p.l1, p.l2, t)).norm());
    const Vec6 b = tip_bias_acceleration(model, data, s.q, s.qd);
    wJd = std::max(wJd, (b.head<2>() - jacobian_dot(p.l1, p.l2, t, s.qd) * s.qd).norm());
  }
  std::printf("  two-link vs closed form: M %.1e, C %.1e, g %.1e, Y_sl %.1e, rnea %.1e, FK %.1e, J %.1e, "
              "Jdot qd %.1e\n", wM, wC, wG, wY, wR, wX, wJ, wJd);
  CHECK_LE(wM, 1e-12);
  CHECK_LE(wC, 1e-12);
  CHECK_LE(wG, 1e-12);
  CHECK_LE(wY, 1e-12);
  CHECK_LE(wR, 1e-12);
  CHECK_LE(wX, 1e-12);
  CHECK_LE(wJ, 1e-12);
  CHECK_LE(wJd, 1e-12);
}

/// Bad descriptions throw std::invalid_argument naming the joint/link and the rule.
void test_validation() {
  const ChainDescription good = random_chain(3, 11);
  CHECK_THROWS_WITH(SerialChain<4>(good), "expects N = 4");
  auto bad = [&](auto edit) {
    ChainDescription d = good;
    edit(d);
    return d;
  };
  CHECK_THROWS_WITH(SerialChain<3>(bad([](ChainDescription& d) { d.joints[1].axis *= 1.5; })), "joint 'joint2'");
  CHECK_THROWS_WITH(SerialChain<3>(bad([](ChainDescription& d) { d.joints[1].axis *= 1.5; })), "unit vector");
  CHECK_THROWS_WITH(SerialChain<3>(bad([](ChainDescription& d) { d.joints[2].inertia[0] = 0.0; })),
                    "link 'link3'");
  CHECK_THROWS_WITH(SerialChain<3>(bad([](ChainDescription& d) { d.joints[2].inertia[0] = -1.0; })),
                    "mass must be > 0");
  CHECK_THROWS_WITH(SerialChain<3>(bad([](ChainDescription& d) { d.joints[0].inertia[4] -= 10.0; })),
                    "centre of mass must be positive semidefinite");
  CHECK_THROWS_WITH(SerialChain<3>(bad([](ChainDescription& d) {
                      // principal moments 1, 1, 3 about the CoM: positive but 3 > 1 + 1
                      d.joints[0].inertia = point_mass(1.0, Eigen::Vector3d::Zero());
                      d.joints[0].inertia[4] = 1.0;
                      d.joints[0].inertia[6] = 1.0;
                      d.joints[0].inertia[9] = 3.0;
                    })),
                    "triangle inequality");
  CHECK_THROWS_WITH(SerialChain<3>(bad([](ChainDescription& d) { d.joints[0].inertia[3] = NAN; })), "finite");
  CHECK_THROWS_WITH(SerialChain<3>(bad([](ChainDescription& d) {
                      d.joints[1].lower = 1.0;
                      d.joints[1].upper = 0.0;
                    })),
                    "lower <= upper");
  CHECK_THROWS_WITH(SerialChain<3>(bad([](ChainDescription& d) { d.joints[1].velocity = 0.0; })),
                    "velocity limit must be > 0");
  CHECK_THROWS_WITH(SerialChain<3>(bad([](ChainDescription& d) { d.joints[1].effort = NAN; })),
                    "effort limit must be > 0");
  CHECK_THROWS_WITH(SerialChain<3>(bad([](ChainDescription& d) { d.joints[2].damping = -0.1; })),
                    "joints[2] (joint 'joint3', link 'link3').damping must be finite and >= 0");
  CHECK_THROWS_WITH(SerialChain<3>(bad([](ChainDescription& d) { d.joints[2].friction = INFINITY; })),
                    "friction must be finite");
  CHECK_THROWS_WITH(SerialChain<3>(bad([](ChainDescription& d) { d.joints[0].placement.R(0, 0) = 2.0; })),
                    "joints[0] (joint 'joint1', link 'link1').placement.R must be a rotation");
  CHECK_THROWS_WITH(SerialChain<3>(bad([](ChainDescription& d) { d.tip.p[0] = NAN; })), "ChainDescription.tip");
  CHECK_THROWS_WITH(SerialChain<3>(bad([](ChainDescription& d) { d.gravity[2] = NAN; })), "gravity");
  CHECK_THROWS_WITH(SerialChain<3>(good).scaled(0.0), "factor");
  CHECK_THROWS_WITH(SerialChain<3>(good).with_payload(Params10::Constant(NAN)), "payload");
  // a nearly unit axis is normalised exactly; the point-mass arm is admitted
  const SerialChain<3> m(bad([](ChainDescription& d) { d.joints[0].axis *= 1.0 + 1e-8; }));
  CHECK_NEAR(m.axis(0).norm(), 1.0, 1e-15);
  CHECK_EQ_INT(SerialChain<2>(two_link_chain(ArmParameters{})).dof(), 2);
  CHECK(m.joint_names()[2] == "joint3");
  CHECK(m.parameters().segment<10>(10) == good.joints[1].inertia);
}

}  // namespace

int main() {
  test_random_chains<1>(3, 100);
  test_random_chains<2>(3, 100);
  test_random_chains<3>(3, 100);
  test_random_chains<4>(3, 100);
  test_random_chains<5>(3, 100);
  test_random_chains<6>(3, 100);
  test_random_chains<7>(3, 100);
  test_two_link();
  test_validation();
  return rac_test::finish("test_chain");
}

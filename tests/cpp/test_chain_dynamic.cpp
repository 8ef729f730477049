// tests/cpp/test_chain_dynamic.cpp: the joint count chosen at run time
// (N = kDynamicJoints, at most kMaxJoints, rac/joint_count.hpp) against the fixed-N
// instantiations: every chain algorithm on the Panda (7), the UR5 (6), an 8-joint
// chain (a prismatic lift under the Panda) and random chains of 1, 6, 7, 8 and 12
// joints (revolute and prismatic mixed) equals the fixed-N result to 1e-13 relative
// (the figures printed say whether bit for bit); identities on random dynamic chains
// of 1 .. 12 joints (M symmetric positive definite, Y_sl theta = RNEA); no allocation
// in any algorithm, in TaskController::step, ChainPlant::step, LoadIdentifier::update
// and ChainTaskSimulation::run; the closed loops of panda_payload (Position3, with the
// load identifier) and ur5_pose (Pose6) with N = kDynamicJoints equal the fixed-N runs
// to 1e-12 (q, tau, P_hat; test_chain_dynamic_loops.cpp); 13 joints refused.
#include <algorithm>
#include <cstdio>
#include <random>
#include <type_traits>
#include <vector>

#include "check.hpp"
#include "test_chain_fixtures.hpp"

#include "rac/task/chain_simulation.hpp"
#include "rac/task/pose.hpp"
#include "rac/task/position3.hpp"
#include "rac/task/inverse_kinematics.hpp"
#include "rac/task/robots/panda.hpp"
#include "rac/task/robots/ur5.hpp"

#if !defined(__GLIBC__)
#error "test_chain_dynamic interposes glibc's allocator; build it on glibc"
#endif
#include "alloc_count.hpp"

using namespace rac;
using namespace rac_chain_test;

namespace {

constexpr int D = kDynamicJoints;
double volatile g_sink = 0.0;

/// The worst relative difference over a group of comparisons and whether all were bitwise.
struct Agreement {
  double worst = 0.0;
  bool bitwise = true;
  template <class A, class B>
  void add(const A& a, const B& b) {
    if (a.rows() != b.rows() || a.cols() != b.cols()) {
      worst = INFINITY;
      bitwise = false;
      return;
    }
    const Eigen::MatrixXd x = a, y = b;
    worst = std::max(worst, (x - y).norm() / std::max(y.norm(), 1e-300));
    if (y.norm() == 0.0) worst = std::max(worst, x.norm());
    for (Eigen::Index i = 0; i < x.size(); ++i) bitwise &= x.data()[i] == y.data()[i];
  }
  void add(double a, double b) {
    add(Eigen::Matrix<double, 1, 1>::Constant(a), Eigen::Matrix<double, 1, 1>::Constant(b));
  }
};

/// Every algorithm with SerialChain<N> and SerialChain<kDynamicJoints> on one description.
template <int N>
Agreement compare_algorithms(const ChainDescription& desc, unsigned seed, const char* name) {
  const SerialChain<N> fm(desc);
  const SerialChain<D> dm(desc);
  CHECK_EQ_INT(dm.dof(), N);
  ChainData<N> fd;
  ChainData<D> dd(dm);
  ChainData<D> dl;  // default-constructed: sized lazily by the algorithms
  std::mt19937 g(seed);
  Agreement ag;
  for (int trial = 0; trial < 5; ++trial) {
    const State<N> s = random_state<N>(g);
    const JointVec<D> q = s.q, qd = s.qd, v = s.v, a = s.a;
    const ChainParams<N> thf = fm.parameters() * 1.1;
    const ChainParams<D> thd = thf;
    ag.add(dm.parameters(), fm.parameters());
    forward_kinematics(fm, fd, s.q);
    forward_kinematics(dm, dd, q);
    ag.add(dd.oMtip.R, fd.oMtip.R);
    ag.add(dd.oMtip.p, fd.oMtip.p);
    ag.add(frame_pose(dd, N / 2, dm.tip()).p, frame_pose(fd, N / 2, fm.tip()).p);
    ChainJacobian<N> Jf, Jdf;
    ChainJacobian<D> Jd, Jdd;
    tip_jacobian(fm, fd, s.q, Jf);
    tip_jacobian(dm, dd, q, Jd);
    ag.add(Jd, Jf);
    tip_jacobian_dot(fm, fd, s.qd, Jdf);
    tip_jacobian_dot(dm, dd, qd, Jdd);
    ag.add(Jdd, Jdf);
    frame_jacobian(fm, fd, s.q, N / 2, fm.tip(), Jf);
    frame_jacobian(dm, dd, q, N / 2, dm.tip(), Jd);
    ag.add(Jd, Jf);
    ag.add(tip_bias_acceleration(dm, dd, q, qd), tip_bias_acceleration(fm, fd, s.q, s.qd));
    ag.add(frame_bias_acceleration(dm, dd, q, qd, N / 2, dm.tip()),
           frame_bias_acceleration(fm, fd, s.q, s.qd, N / 2, fm.tip()));
    ag.add(rnea(dm, dd, q, qd, a), rnea(fm, fd, s.q, s.qd, s.a));
    ag.add(rnea(dm, dl, thd, q, qd, a), rnea(fm, fd, thf, s.q, s.qd, s.a));
    ag.add(rnea_slotine_li(dm, dd, q, qd, v, a), rnea_slotine_li(fm, fd, s.q, s.qd, s.v, s.a));
    ag.add(rnea_slotine_li(dm, dd, thd, q, qd, v, a), rnea_slotine_li(fm, fd, thf, s.q, s.qd, s.v, s.a));
    ChainRegressor<N> Yf;
    ChainRegressor<D> Yd;
    regressor_slotine_li(fm, fd, s.q, s.qd, s.v, s.a, Yf);
    regressor_slotine_li(dm, dl, q, qd, v, a, Yd);
    ag.add(Yd, Yf);
    JointMat<N> Mf, Cf;
    JointMat<D> Md, Cd;
    crba(fm, fd, s.q, Mf);
    crba(dm, dd, q, Md);
    ag.add(Md, Mf);
    crba(fm, fd, thf, s.q, Mf);
    crba(dm, dl, thd, q, Md);
    ag.add(Md, Mf);
    coriolis_matrix(fm, fd, s.q, s.qd, Cf);
    coriolis_matrix(dm, dd, q, qd, Cd);
    ag.add(Cd, Cf);
    coriolis_matrix(fm, fd, thf, s.q, s.qd, Cf);
    coriolis_matrix(dm, dl, thd, q, qd, Cd);
    ag.add(Cd, Cf);
    ag.add(gravity_torque(dm, dd, q), gravity_torque(fm, fd, s.q));
    ag.add(gravity_torque(dm, dl, thd, q), gravity_torque(fm, fd, thf, s.q));
    ag.add(aba(dm, dd, q, qd, a), aba(fm, fd, s.q, s.qd, s.a));
    ag.add(aba(dm, dl, thd, q, qd, a), aba(fm, fd, thf, s.q, s.qd, s.a));
    ag.add(forward_dynamics_crba(dm, dd, q, qd, a), forward_dynamics_crba(fm, fd, s.q, s.qd, s.a));
    ag.add(forward_dynamics_crba(dm, dl, thd, q, qd, a), forward_dynamics_crba(fm, fd, thf, s.q, s.qd, s.a));
    ag.add(friction_torque(dm, qd, 0.01), friction_torque(fm, s.qd, 0.01));
    ag.add(friction_torque(dm, qd), friction_torque(fm, s.qd));
    CHECK_EQ_INT(check_state(dm, q, qd), check_state(fm, s.q, s.qd));
    CHECK_EQ_INT(check_effort(dm, JointVec<D>(100.0 * a)), check_effort(fm, JointVec<N>(100.0 * s.a)));
    JointRowsMat<N, 10> Ylf;
    JointRowsMat<D, 10> Yld;
    ag.add(link_torques(dm, dd, thd, q, qd, a, Cd, Yld), link_torques(fm, fd, thf, s.q, s.qd, s.a, Cf, Ylf));
    ag.add(Cd, Cf);
    ag.add(Yld, Ylf);
    ag.add(link_torques(dm, dl, thd, q, qd, a, dm.tip(), Cd, Yld),
           link_torques(fm, fd, thf, s.q, s.qd, s.a, fm.tip(), Cf, Ylf));
    ag.add(Cd, Cf);
    ag.add(Yld, Ylf);
    const Params10 pl = point_mass(0.7, Eigen::Vector3d(0.01, 0.02, 0.05));
    ag.add(dm.parameters_with_payload(pl), fm.parameters_with_payload(pl));
    ag.add(dm.scaled(0.8).parameters(), fm.scaled(0.8).parameters());
  }
  // the plant: 20 steps of each method, with a payload attached after 5
  for (int method = 0; method < 2; ++method) {
    ChainPlantConfig pc;
    pc.method = method == 0 ? ForwardDynamicsMethod::aba : ForwardDynamicsMethod::crba_cholesky;
    pc.substeps = 2;
    ChainPlant<N> pf(fm, pc);
    ChainPlant<D> pd(dm, pc);
    const State<N> s = random_state<N>(g);
    pf.reset(0.3 * s.q, 0.3 * s.qd);
    pd.reset(JointVec<D>(0.3 * s.q), JointVec<D>(0.3 * s.qd));
    pf.attach_payload(point_mass(0.5, Eigen::Vector3d(0.0, 0.0, 0.05)), 0.005);
    pd.attach_payload(point_mass(0.5, Eigen::Vector3d(0.0, 0.0, 0.05)), 0.005);
    for (int k = 0; k < 20; ++k) {
      const JointVec<N> tau = 0.5 * s.a;
      CHECK_EQ_INT(pd.step(JointVec<D>(tau)), pf.step(tau));
    }
    ag.add(pd.q(), pf.q());
    ag.add(pd.qd(), pf.qd());
    ag.add(pd.qdd(), pf.qdd());
  }
  // configuration time: base parameters and inverse kinematics
  const BaseParameters<N> bf(fm, 20);
  const BaseParameters<D> bdp(dm, 20);
  CHECK_EQ_INT(bdp.rank(), bf.rank());
  CHECK_EQ_INT(bdp.full(), 10 * N);
  if (bdp.rank() == bf.rank()) ag.add(bdp.map(), bf.map());
  {
    JointVec<N> qf = JointVec<N>::Constant(0.2);
    JointVec<D> qdyn = JointVec<D>::Constant(N, 0.2);
    ChainData<N> d1;
    forward_kinematics(fm, d1, JointVec<N>(JointVec<N>::Constant(0.3)));
    const Eigen::Vector3d target = d1.oMtip.p;
    const IkResult rf = inverse_kinematics(fm, qf, target, nullptr, 1e-10, 200);
    const IkResult rd = inverse_kinematics(dm, qdyn, target, nullptr, 1e-10, 200);
    CHECK(rf.converged == rd.converged);
    CHECK_EQ_INT(rf.iterations, rd.iterations);
    ag.add(qdyn, qf);
  }
  CHECK_MSG(ag.worst <= 1e-13, "%s: worst relative difference %.3g (N = %.0f)", ag.worst, double(N));
  (void)name;
  return ag;
}

/// Identities and allocations on a random dynamic chain of n joints.
void dynamic_identities(int n, unsigned seed, double& worst_identity, long& allocs) {
  const SerialChain<D> model(random_chain(n, seed, 0.4));
  CHECK_EQ_INT(model.dof(), n);
  ChainData<D> data(model);
  std::mt19937 g(seed + 17);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto rv = [&]() {
    JointVec<D> x(n);
    for (int i = 0; i < n; ++i) x[i] = 2.0 * u(g);
    return x;
  };
  const JointVec<D> q = rv(), qd = rv(), v = rv(), a = rv();
  JointMat<D> M, C;
  crba(model, data, q, M);
  CHECK_EQ_INT(M.rows(), n);
  CHECK((M - M.transpose()).cwiseAbs().maxCoeff() == 0.0);
  Eigen::LLT<JointMat<D>> llt(M);
  CHECK(llt.info() == Eigen::Success);
  ChainRegressor<D> Y;
  regressor_slotine_li(model, data, q, qd, v, a, Y);
  CHECK_EQ_INT(Y.rows(), n);
  CHECK_EQ_INT(Y.cols(), 10 * n);
  const JointVec<D> Yth = Y * model.parameters();
  const JointVec<D> sl = rnea_slotine_li(model, data, q, qd, v, a);
  coriolis_matrix(model, data, q, qd, C);
  const JointVec<D> MaCvg = M * a + C * v + gravity_torque(model, data, q);
  const JointVec<D> r = rnea(model, data, q, qd, a);
  const JointVec<D> slq = rnea_slotine_li(model, data, q, qd, qd, a);
  const JointVec<D> ab = aba(model, data, q, qd, r);
  worst_identity = std::max({worst_identity, rel_err(Yth, sl), rel_err(MaCvg, sl), rel_err(slq, r), rel_err(ab, a)});
  CHECK_LE(rel_err(Yth, sl), 1e-12);
  CHECK_LE(rel_err(MaCvg, sl), 1e-12);
  CHECK_LE(rel_err(slq, r), 1e-12);
  CHECK_LE(rel_err(ab, a), 1e-9);

  // no allocation in any real-time function (warm-up pass, then the counted one)
  const ChainParams<D> th = model.parameters() * 1.1;
  ChainJacobian<D> J, Jd;
  JointRowsMat<D, 10> Yl;
  ChainPlant<D> plant(model);
  plant.reset(JointVec<D>(0.1 * q), JointVec<D>(0.1 * qd));
  plant.attach_payload(point_mass(0.5, Eigen::Vector3d(0.0, 0.0, 0.05)), 0.002);
  ChainPlantConfig cc;
  cc.method = ForwardDynamicsMethod::crba_cholesky;
  cc.substeps = 2;
  ChainPlant<D> plant2(model, cc);
  const BaseParameters<D> bp(model, 20);
  BaseParameters<D>::BaseVec tb;
  BaseParameters<D>::BaseRegressor Yb;
  adaptation::LoadIdentifierConfig ic;
  adaptation::LoadIdentifier<D> id(model, ic);
  ChainData<D> lazy;  // default-constructed, sized by the algorithms
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 1) rac_alloc_count::start();
    double acc = 0.0;
    for (ChainData<D>* dp : {&data, &lazy}) {
      ChainData<D>& d = *dp;
      forward_kinematics(model, d, q);
      acc += tip_pose(model, d).p.sum() + frame_pose(d, n - 1, model.tip()).p.sum();
      tip_jacobian(model, d, q, J);
      tip_jacobian_dot(model, d, qd, Jd);
      frame_jacobian(model, d, q, n / 2, model.tip(), J);
      acc += J.sum() + Jd.sum() + tip_bias_acceleration(model, d, q, qd).sum();
      acc += frame_bias_acceleration(model, d, q, qd, n / 2, model.tip()).sum();
      acc += rnea(model, d, q, qd, a).sum() + rnea(model, d, th, q, qd, a).sum();
      acc += rnea_slotine_li(model, d, q, qd, v, a).sum() + rnea_slotine_li(model, d, th, q, qd, v, a).sum();
      regressor_slotine_li(model, d, q, qd, v, a, Y);
      crba(model, d, q, M);
      crba(model, d, th, q, M);
      coriolis_matrix(model, d, q, qd, C);
      coriolis_matrix(model, d, th, q, qd, C);
      acc += Y.sum() + M.sum() + C.sum() + gravity_torque(model, d, q).sum() + gravity_torque(model, d, th, q).sum();
      acc += aba(model, d, q, qd, a).sum() + aba(model, d, th, q, qd, a).sum();
      acc += forward_dynamics_crba(model, d, q, qd, a).sum() + forward_dynamics_crba(model, d, th, q, qd, a).sum();
      acc += link_torques(model, d, th, q, qd, a, C, Yl).sum() + Yl.sum();
      acc += link_torques(model, d, th, q, qd, a, model.tip(), C, Yl).sum() + C.sum();
    }
    acc += friction_torque(model, qd, 0.01).sum() + double(check_state(model, q, qd)) + double(check_effort(model, a));
    bp.to_base(th, tb);
    bp.regressor(Y, Yb);
    acc += tb.sum() + Yb.sum();
    acc += double(plant.step(JointVec<D>(0.1 * a))) + double(plant2.step(JointVec<D>(0.1 * a), JointVec<D>(0.01 * a)));
    acc += plant.q().sum() + plant2.qd().sum();
    id.update(q, qd, a);
    id.update(JointVec<D>(q + 0.001 * qd), qd, a);
    acc += id.estimate().sum() + id.payload().sum();
    g_sink = g_sink + acc;
    if (pass == 1) {
      const long c = rac_alloc_count::stop();
      allocs = std::max(allocs, c);
      CHECK_MSG(c == 0, "allocations in the dynamic algorithms: %.0f (n = %.0f)", double(c), double(n));
    }
  }
}

}  // namespace

void closed_loops();  // test_chain_dynamic_loops.cpp
void dynamic_alloc_start() noexcept { rac_alloc_count::start(); }
long dynamic_alloc_stop() noexcept { return rac_alloc_count::stop(); }

int main() {
  std::printf("test_chain_dynamic: N = kDynamicJoints (at most kMaxJoints = %d) against fixed N\n", kMaxJoints);
  // the 8-joint chain: a prismatic lift (along z) under the Panda
  ChainDescription lift = robots::panda();
  {
    JointDescription j;
    j.name = "lift";
    j.link = "carriage";
    j.type = JointType::prismatic;
    j.axis = Eigen::Vector3d::UnitZ();
    j.inertia = point_mass(8.0, Eigen::Vector3d(0.0, 0.0, 0.1)) + point_mass(2.0, Eigen::Vector3d(0.1, 0.0, 0.0));
    j.lower = -0.5;
    j.upper = 0.5;
    j.velocity = 0.5;
    j.effort = 1000.0;
    j.damping = 5.0;
    lift.joints.insert(lift.joints.begin(), j);
    lift.name = "panda_on_lift";
  }
  struct Row {
    const char* name;
    Agreement ag;
  };
  std::vector<Row> rows;
  rows.push_back({"panda (7)", compare_algorithms<7>(robots::panda(), 1, "panda")});
  rows.push_back({"ur5 (6)", compare_algorithms<6>(robots::ur5(), 2, "ur5")});
  rows.push_back({"panda on a lift (8)", compare_algorithms<8>(lift, 3, "lift")});
  rows.push_back({"random (1)", compare_algorithms<1>(random_chain(1, 11, 0.5), 4, "random1")});
  rows.push_back({"random prismatic (1)", compare_algorithms<1>(random_chain(1, 12, 1.0), 5, "random1p")});
  rows.push_back({"random (6)", compare_algorithms<6>(random_chain(6, 13, 0.4), 6, "random6")});
  rows.push_back({"random (7)", compare_algorithms<7>(random_chain(7, 14, 0.4), 7, "random7")});
  rows.push_back({"random (8)", compare_algorithms<8>(random_chain(8, 15, 0.4), 8, "random8")});
  rows.push_back({"random (12)", compare_algorithms<12>(random_chain(12, 16, 0.4), 9, "random12")});
  for (const Row& r : rows)
    std::printf("  algorithms, %-22s dynamic vs fixed: worst relative difference %.2g (%s)\n", r.name, r.ag.worst,
                r.ag.bitwise ? "bitwise" : "not bitwise");

  double worst_identity = 0.0;
  long allocs = 0;
  for (int n = 1; n <= kMaxJoints; ++n)
    for (unsigned seed = 0; seed < 3; ++seed) dynamic_identities(n, 100 * n + seed, worst_identity, allocs);
  std::printf("  random dynamic chains of 1 .. %d joints: worst identity error (Y theta = rnea_sl = M a + C v + g, "
              "rnea, aba) %.2g; most allocations in one pass %ld\n",
              kMaxJoints, worst_identity, allocs);

  // 13 joints refused; a fixed N with the wrong count too
  CHECK_THROWS_WITH(SerialChain<D>(random_chain(13, 5)), "13 moving joints");
  CHECK_THROWS_WITH(SerialChain<D>(random_chain(13, 5)), "kMaxJoints = 12");
  ChainDescription empty = random_chain(1, 5);
  empty.joints.clear();
  CHECK_THROWS_WITH(SerialChain<D>(empty), "0 moving joints");
  CHECK_THROWS_WITH(SerialChain<7>(random_chain(6, 5)), "expects N = 7");
  CHECK_THROWS_WITH((TaskControllerConfig<ChainModel<D>, 3>(10, 13)), "dof must be 1 .. kMaxJoints");
  {
    // a dynamic configuration of the wrong size, and a task the arm cannot hold
    const SerialChain<D> ur5(robots::ur5());
    ChainModel<D> cm(ur5, Unknown::payload);
    TaskControllerConfig<ChainModel<D>, 3> small(10, 5);
    CHECK_THROWS_WITH((TaskController<ChainModel<D>, Position3>(cm, small)), "K must have 6 entries");
    TaskControllerConfig<ChainModel<D>, 3> unsized(10);
    CHECK_THROWS_WITH((TaskController<ChainModel<D>, Position3>(cm, unsized)), "Config(num_parameters, dof)");
    const SerialChain<D> two(random_chain(2, 9));
    ChainModel<D> cm2(two, Unknown::payload);
    CHECK_THROWS_WITH((TaskController<ChainModel<D>, Position3>(cm2, TaskControllerConfig<ChainModel<D>, 3>(10, 2))),
                      "needs at least 3 joints");
  }

  closed_loops();
  return rac_test::finish("test_chain_dynamic");
}

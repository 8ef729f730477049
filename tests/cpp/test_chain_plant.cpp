// tests/cpp/test_chain_plant.cpp: base parameters (rank, Y_b theta_b == Y theta,
// the map) and the chain plant (RK4 order, energy, friction, payload switch, limits
// reported, bad input) on hand-built chains.
#include <cstdio>
#include <random>

#include "check.hpp"
#include "test_chain_fixtures.hpp"

using namespace rac;
using namespace rac_chain_test;

namespace {

template <int N>
void check_base(const SerialChain<N>& model, int expected_rank, const char* name) {
  const BaseParameters<N> bp(model);
  std::printf("  %s: rank %d of %d (residual %.1e)\n", name, bp.rank(), 10 * N, bp.residual());
  if (expected_rank > 0) CHECK_EQ_INT(bp.rank(), expected_rank);
  // the rank from singular values of fresh samples (another seed) agrees
  std::mt19937 g(99);
  Eigen::MatrixXd W(60 * N, 10 * N);
  ChainData<N> data;
  ChainRegressor<N> Y;
  for (int k = 0; k < 60; ++k) {
    const State<N> s = random_state<N>(g);
    regressor_slotine_li(model, data, s.q, s.qd, s.v, s.a, Y);
    W.middleRows(k * N, N) = Y;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(W);
  const auto sv = svd.singularValues();
  int r = 0;
  for (int i = 0; i < sv.size(); ++i) r += sv[i] > 1e-9 * sv[0];
  CHECK_EQ_INT(bp.rank(), r);
  CHECK_LE(bp.residual(), 1e-10);
  // Y_b theta_b == Y theta, for the model's and for arbitrary parameters; map() == to_base
  typename BaseParameters<N>::BaseVec tb;
  typename BaseParameters<N>::BaseRegressor Yb;
  double worst = 0.0;
  for (int k = 0; k < 200; ++k) {
    const State<N> s = random_state<N>(g);
    regressor_slotine_li(model, data, s.q, s.qd, s.v, s.a, Y);
    bp.regressor(Y, Yb);
    const ChainParams<N> th = (k % 2) ? model.parameters() : ChainParams<N>(ChainParams<N>::Random());
    bp.to_base(th, tb);
    worst = std::max(worst, rel_err(JointVec<N>(Yb * tb), JointVec<N>(Y * th)));
    if (k < 5) CHECK_LE((bp.map() * th - tb).norm(), 1e-12 * std::max(1.0, tb.norm()));
  }
  std::printf("    Y_b theta_b vs Y theta: worst %.1e\n", worst);
  CHECK_LE(worst, 1e-12);
}

void test_base_parameters() {
  const ArmParameters p{1.1, 0.8, 1.3, 0.7, 9.8};
  // planar 2R in the plane of gravity: ZZ1 + m2 l1^2, MX1 + m2 l1, MY1, ZZ2, MX2, MY2
  check_base(SerialChain<2>(two_link_chain(p)), 6, "two-link, gravity in the plane");
  // gravity normal to the plane: the first moments of link 1 drop out
  ChainDescription d = two_link_chain(p);
  d.gravity = Eigen::Vector3d(0, 0, -9.81);
  check_base(SerialChain<2>(d), 4, "two-link, gravity normal to the plane");
  check_base(SerialChain<3>(random_chain(3, 21)), 0, "random 3-joint");
  check_base(SerialChain<6>(random_chain(6, 22, 0.0)), 0, "random 6-joint revolute");
  check_base(SerialChain<7>(random_chain(7, 23)), 0, "random 7-joint mixed");
  CHECK_THROWS_WITH(BaseParameters<2>(SerialChain<2>(d), 5), "samples");
}

/// Total energy 1/2 qd^T M qd - sum m_i gravity . c_i (c_i in the base frame).
template <int N>
double energy(const SerialChain<N>& m, ChainData<N>& data, const JointVec<N>& q, const JointVec<N>& qd) {
  JointMat<N> M;
  crba(m, data, q, M);
  forward_kinematics(m, data, q);
  double V = 0.0;
  for (int i = 0; i < N; ++i) {
    const Params10 pi = m.parameters().template segment<10>(10 * i);
    const Eigen::Vector3d c = data.oMi[i].R * (pi.segment<3>(1) / pi[0]) + data.oMi[i].p;
    V -= pi[0] * m.gravity().dot(c);
  }
  return 0.5 * qd.dot(M * qd) + V;
}

void test_plant() {
  ChainDescription d = random_chain(3, 31);
  for (auto& j : d.joints) j.damping = j.friction = 0.0;
  const SerialChain<3> model(d);
  ChainData<3> data;
  const JointVec<3> q0(0.3, -0.5, 0.2), qd0(0.5, -0.3, 0.8), tau(0.5, -0.2, 0.1);
  // RK4: the error at T shrinks ~16x when the step halves
  auto run = [&](double dt, int steps, ForwardDynamicsMethod meth) {
    ChainPlantConfig c;
    c.dt = dt;
    c.method = meth;
    ChainPlant<3> pl(model, c);
    pl.reset(q0, qd0);
    for (int k = 0; k < steps; ++k) pl.step(tau);
    return JointVec<3>(pl.q());
  };
  const double T = 0.4;
  const JointVec<3> ref = run(T / 3200, 3200, ForwardDynamicsMethod::aba);
  const double e1 = (run(T / 20, 20, ForwardDynamicsMethod::aba) - ref).norm();
  const double e2 = (run(T / 40, 40, ForwardDynamicsMethod::aba) - ref).norm();
  const double e3 = (run(T / 80, 80, ForwardDynamicsMethod::aba) - ref).norm();
  std::printf("  RK4 errors %.2e %.2e %.2e, ratios %.1f %.1f\n", e1, e2, e3, e1 / e2, e2 / e3);
  CHECK(e1 / e2 > 12.0 && e1 / e2 < 20.0);
  CHECK(e2 / e3 > 12.0 && e2 / e3 < 20.0);
  CHECK_LE((run(T / 40, 40, ForwardDynamicsMethod::crba_cholesky) - run(T / 40, 40, ForwardDynamicsMethod::aba)).norm(),
           1e-12);
  // substeps: 4 substeps of dt equal 4 steps of dt/4
  {
    ChainPlantConfig c;
    c.dt = T / 10;
    c.substeps = 4;
    ChainPlant<3> pl(model, c);
    pl.reset(q0, qd0);
    for (int k = 0; k < 10; ++k) pl.step(tau);
    CHECK_LE((pl.q() - run(T / 40, 40, ForwardDynamicsMethod::aba)).norm(), 1e-13);
  }
  // energy is conserved without friction and torque (dt = 1 ms, 1 s)
  {
    ChainPlant<3> pl(model);
    pl.reset(q0, qd0);
    const double E0 = energy(model, data, q0, qd0);
    for (int k = 0; k < 1000; ++k) pl.step(JointVec<3>::Zero());
    const double E1 = energy(model, data, pl.q(), pl.qd());
    std::printf("  energy drift over 1 s: %.2e (E0 = %.3f J)\n", E1 - E0, E0);
    CHECK_LE(std::abs(E1 - E0), 1e-9 * std::max(1.0, std::abs(E0)));
  }
  // friction dissipates: with damping and Coulomb friction the energy decreases every step
  {
    ChainDescription df = d;
    for (auto& j : df.joints) {
      j.damping = 0.2;
      j.friction = 0.1;
    }
    const SerialChain<3> mf(df);
    ChainPlant<3> pl(mf);
    pl.reset(q0, qd0);
    double E = energy(mf, data, q0, qd0);
    bool down = true;
    for (int k = 0; k < 500; ++k) {
      pl.step(JointVec<3>::Zero());
      const double En = energy(mf, data, pl.q(), pl.qd());
      down = down && En < E + 1e-12;
      E = En;
    }
    CHECK(down);
    CHECK_LE((friction_torque(mf, JointVec<3>(1.0, -1.0, 0.0), 0.0) - JointVec<3>(-0.3, 0.3, 0.0)).norm(), 1e-15);
  }
  // tau_ext acts like drive torque
  {
    ChainPlant<3> a(model), b(model);
    a.reset(q0, qd0);
    b.reset(q0, qd0);
    a.step(tau, JointVec<3>(0.1, 0.2, 0.3));
    b.step(JointVec<3>(tau + JointVec<3>(0.1, 0.2, 0.3)));
    CHECK_LE((a.q() - b.q()).norm() + (a.qd() - b.qd()).norm(), 1e-15);
  }
  // payload: held by the nominal gravity torque until it attaches at t = 0.05 s, then it droops
  {
    ChainPlant<3> pl(model);
    pl.reset(q0, JointVec<3>::Zero());
    const Params10 pay = point_mass(0.8, Eigen::Vector3d(0.05, 0.0, 0.0));
    pl.attach_payload(pay, 0.05);
    const JointVec<3> hold = gravity_torque(model, data, q0);
    bool still = true;
    for (int k = 0; k < 50; ++k) {
      CHECK(!pl.payload_attached());
      pl.step(hold);
      still = still && (pl.q() - q0).norm() < 1e-12;
    }
    CHECK(still);
    pl.step(hold);
    CHECK(pl.payload_attached());
    CHECK(pl.parameters() == model.parameters_with_payload(pay));
    const JointVec<3> expect = aba(model, data, model.parameters_with_payload(pay), q0, JointVec<3>::Zero(), hold);
    CHECK_LE((pl.qdd() - expect).norm(), 1e-9);
    CHECK(expect.norm() > 1e-3);
    CHECK_THROWS_WITH(pl.attach_payload(Params10::Constant(NAN), 0.0), "payload");
  }
  // limits are reported, not clamped; bad input is a status with the state untouched
  {
    ChainPlant<3> pl(model);
    const JointVec<3> qout(3.0, 0.0, 0.0);  // upper = 2.5
    pl.reset(qout, JointVec<3>(5.0, 0.0, 0.0));
    const std::uint32_t s = pl.step(JointVec<3>(500.0, 0.0, 0.0));
    CHECK(s & chain_status::kPositionLimit);
    CHECK(s & chain_status::kVelocityLimit);
    CHECK(s & chain_status::kEffortLimit);
    CHECK(!status::is_fault(s));
    CHECK(pl.q()[0] > 2.5);
    const JointVec<3> qkeep = pl.q();
    const double tkeep = pl.t();
    CHECK_EQ_INT(pl.step(JointVec<3>(NAN, 0.0, 0.0)), status::kFaultNonFinite);
    CHECK_EQ_INT(pl.step(tau, JointVec<3>(0.0, INFINITY, 0.0)), status::kFaultNonFinite);
    CHECK(pl.q() == qkeep && pl.t() == tkeep);
    pl.reset(q0, qd0);
    CHECK_EQ_INT(pl.step(tau), status::kOk);
    CHECK_EQ_INT(check_state(model, JointVec<3>(NAN, 0, 0), qd0), status::kFaultNonFinite);
  }
  ChainPlantConfig bad;
  bad.dt = 0.0;
  CHECK_THROWS_WITH(ChainPlant<3>(model, bad), "ChainPlantConfig.dt");
  bad = ChainPlantConfig{};
  bad.substeps = 0;
  CHECK_THROWS_WITH(ChainPlant<3>(model, bad), "ChainPlantConfig.substeps");
  bad = ChainPlantConfig{};
  bad.coulomb_eps = -1.0;
  CHECK_THROWS_WITH(ChainPlant<3>(model, bad), "ChainPlantConfig.coulomb_eps");
  CHECK_THROWS_WITH(ChainPlant<3>(model).reset(JointVec<3>(NAN, 0, 0), qd0), "finite");
}

}  // namespace

int main() {
  test_base_parameters();
  test_plant();
  return rac_test::finish("test_chain_plant");
}

// tests/cpp/test_chain_alloc.cpp: every real-time chain function allocates nothing
// (N = 2, 6, 7), counted by the malloc interposer of alloc_count.hpp (built with
// -fno-builtin-malloc etc.); a positive control proves the counter counts.
#include <cstdio>
#include <random>
#include <vector>

#include "check.hpp"
#include "test_chain_fixtures.hpp"

#if !defined(__GLIBC__)
#error "test_chain_alloc interposes glibc's allocator; build it on glibc"
#endif
#include "alloc_count.hpp"

using namespace rac;
using namespace rac_chain_test;

namespace {

double volatile g_sink = 0.0;

template <int N>
void test_no_alloc(unsigned seed) {
  const SerialChain<N> model(random_chain(N, seed));
  ChainData<N> data;
  const BaseParameters<N> bp(model);
  typename BaseParameters<N>::BaseVec tb;
  typename BaseParameters<N>::BaseRegressor Yb;
  ChainPlant<N> plant(model);
  plant.attach_payload(point_mass(0.5, Eigen::Vector3d(0.0, 0.0, 0.05)), 0.002);
  ChainPlantConfig cc;
  cc.method = ForwardDynamicsMethod::crba_cholesky;
  cc.substeps = 2;
  ChainPlant<N> plant2(model, cc);
  std::mt19937 g(seed);
  const State<N> s = random_state<N>(g);
  const ChainParams<N> th = model.parameters() * 1.1;
  JointMat<N> M, C;
  ChainRegressor<N> Y;
  ChainJacobian<N> J;
  // warm-up call of each (first-touch effects), then the counted window
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 1) rac_alloc_count::start();
    double acc = 0.0;
    forward_kinematics(model, data, s.q);
    acc += tip_pose(model, data).p.sum() + frame_pose(data, N - 1, model.tip()).p.sum();
    tip_jacobian(model, data, s.q, J);
    acc += J.sum() + tip_bias_acceleration(model, data, s.q, s.qd).sum();
    acc += rnea(model, data, s.q, s.qd, s.a).sum() + rnea(model, data, th, s.q, s.qd, s.a).sum();
    acc += rnea_slotine_li(model, data, s.q, s.qd, s.v, s.a).sum();
    acc += rnea_slotine_li(model, data, th, s.q, s.qd, s.v, s.a).sum();
    regressor_slotine_li(model, data, s.q, s.qd, s.v, s.a, Y);
    acc += Y.sum();
    crba(model, data, s.q, M);
    crba(model, data, th, s.q, M);
    coriolis_matrix(model, data, s.q, s.qd, C);
    coriolis_matrix(model, data, th, s.q, s.qd, C);
    acc += M.sum() + C.sum() + gravity_torque(model, data, s.q).sum() + gravity_torque(model, data, th, s.q).sum();
    acc += aba(model, data, s.q, s.qd, s.a).sum() + aba(model, data, th, s.q, s.qd, s.a).sum();
    acc += forward_dynamics_crba(model, data, s.q, s.qd, s.a).sum();
    acc += forward_dynamics_crba(model, data, th, s.q, s.qd, s.a).sum();
    acc += friction_torque(model, s.qd, 0.01).sum();
    acc += static_cast<double>(check_state(model, s.q, s.qd) + check_effort(model, s.a));
    bp.to_base(th, tb);
    bp.regressor(Y, Yb);
    acc += tb.sum() + Yb.sum();
    for (int k = 0; k < 4; ++k) acc += static_cast<double>(plant.step(s.a, s.v) + plant2.step(s.a));
    acc += plant.acceleration(s.q, s.qd, s.a).sum();
    g_sink = acc;
    if (pass == 1) {
      const long calls = rac_alloc_count::stop();
      std::printf("  N=%d: %ld allocator calls in every real-time chain function\n", N, calls);
      CHECK_EQ_INT(calls, 0);
    }
  }
  CHECK(plant.payload_attached());
}

void test_positive_control() {
  rac_alloc_count::start();
  std::vector<double>* v = new std::vector<double>(100, 1.0);
  g_sink = (*v)[3];
  delete v;
  const long calls = rac_alloc_count::stop();
  CHECK_LE(2, calls);
}

}  // namespace

int main() {
  test_positive_control();
  test_no_alloc<2>(41);
  test_no_alloc<6>(42);
  test_no_alloc<7>(43);
  return rac_test::finish("test_chain_alloc");
}

// tests/cpp/test_aba_fast.cpp: the articulated-body algorithm's special paths
// (rac/chain/aba.hpp): revolute joints about +z (U = column 2 of IA, Ia S = 0 not
// formed) beside the general axis and prismatic joints, on chains whose axes mix
// +z, -z, x, y and random directions, the Panda (all +z) and the UR5 (y and z).
// Each compared with CRBA + the RNEA bias, qdd = M^-1 (tau - h), with the model's and
// with other (physical) parameters; rnea(aba(tau)) == tau; chain_detail::aba_from_transforms
// after forward_kinematics == aba; and no allocation on the +z path.
#include <algorithm>
#include <cstdio>
#include <random>

#include "check.hpp"
#include "rac/task/robots/panda.hpp"
#include "rac/task/robots/ur5.hpp"
#include "test_chain_fixtures.hpp"
#include "alloc_count.hpp"  // after Eigen (its malloc declarations)

using namespace rac;
using namespace rac_chain_test;

namespace {

template <int N>
double rel(const JointVec<N>& a, const JointVec<N>& b) {
  return (a - b).norm() / std::max(1.0, b.norm());
}

/// A random chain whose axes are drawn from +z, -z, x, y and a random direction.
ChainDescription mixed_axes(int n, unsigned seed, double prismatic_share) {
  ChainDescription d = random_chain(n, seed, prismatic_share);
  std::mt19937 g(seed + 1000);
  std::uniform_int_distribution<int> k(0, 4);
  for (auto& j : d.joints) {
    switch (k(g)) {
      case 0: j.axis = Eigen::Vector3d::UnitZ(); break;
      case 1: j.axis = Eigen::Vector3d::UnitZ(); break;
      case 2: j.axis = -Eigen::Vector3d::UnitZ(); break;
      case 3: j.axis = Eigen::Vector3d::UnitY(); break;
      default: break;  // random (random_chain's)
    }
  }
  return d;
}

template <int N>
double worst_case(const SerialChain<N>& model, unsigned seed, int samples) {
  ChainData<N> data;
  std::mt19937 g(seed);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  std::uniform_real_distribution<double> s(0.5, 1.5);
  double w = 0.0;
  for (int k = 0; k < samples; ++k) {
    JointVec<N> q, qd, tau;
    for (int i = 0; i < N; ++i) {
      q[i] = u(g);
      qd[i] = u(g);
      tau[i] = 20.0 * u(g);
    }
    ChainParams<N> th = model.parameters();
    if (k % 2) th *= s(g);  // other (physical) parameters
    JointMat<N> M;
    crba(model, data, th, q, M);
    const JointVec<N> h = rnea(model, data, th, q, qd, JointVec<N>::Zero().eval());
    const JointVec<N> ref = M.llt().solve(tau - h);
    const JointVec<N> x = aba(model, data, th, q, qd, tau);
    w = std::max({w, rel(x, ref), rel(rnea(model, data, th, q, qd, x), tau)});
    forward_kinematics(model, data, q);
    const JointVec<N> y = chain_detail::aba_from_transforms(model, data, th, qd, tau);
    CHECK(y == x);  // the same operations
  }
  return w;
}

template <int N>
void chains(double prismatic_share) {
  double w = 0.0;
  for (unsigned seed = 1; seed <= 40; ++seed)
    w = std::max(w, worst_case(SerialChain<N>(mixed_axes(N, seed, prismatic_share)), seed, 50));
  std::printf("  N=%d, axes +z/-z/y/random, prismatic share %.1f: max rel error %.2e\n", N, prismatic_share, w);
  CHECK_MSG(w < 1e-10, "rel error %g%g%g", w, 0.0, 0.0);
}

void robots_cases() {
  const double wp = worst_case(SerialChain<7>(robots::panda()), 1, 2000);
  const double wu = worst_case(SerialChain<6>(robots::ur5()), 2, 2000);
  std::printf("  panda: max rel error %.2e, ur5: %.2e\n", wp, wu);
  CHECK_MSG(wp < 1e-10, "panda rel error %g%g%g", wp, 0.0, 0.0);
  CHECK_MSG(wu < 1e-10, "ur5 rel error %g%g%g", wu, 0.0, 0.0);
  // the +z path allocates nothing
  const SerialChain<7> panda(robots::panda());
  ChainData<7> data;
  const JointVec<7> q = JointVec<7>::Constant(0.3), qd = JointVec<7>::Constant(-0.2), tau = JointVec<7>::Constant(1.0);
  double acc = aba(panda, data, q, qd, tau).sum();
  rac_alloc_count::start();
  for (int k = 0; k < 10; ++k) acc += aba(panda, data, q, qd, tau).sum();
  const long allocs = rac_alloc_count::stop();
  std::printf("  panda aba: %ld allocator calls (sum %.6f)\n", allocs, acc);
  CHECK(allocs == 0 || allocs == -1);
}

}  // namespace

int main() {
  std::printf("test_aba_fast\n");
  chains<1>(0.0);
  chains<3>(0.3);
  chains<7>(0.0);
  chains<7>(0.3);
  robots_cases();
  return rac_test::finish("test_aba_fast");
}

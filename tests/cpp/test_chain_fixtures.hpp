// tests/cpp/test_chain_fixtures.hpp: chains built by hand for the chain tests:
// random chains (random axes, placements, physically consistent inertias, revolute
// and prismatic mixed, seeded) and the paper's two-link arm as a chain.
#pragma once

#include <cmath>
#include <random>
#include <string>

#include "rac/arm_parameters.hpp"
#include "rac/chain/chain.hpp"

namespace rac_chain_test {

using rac::ChainDescription;
using rac::JointDescription;
using rac::Transform;

inline Eigen::Vector3d rand_vec(std::mt19937& g, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  return Eigen::Vector3d(u(g), u(g), u(g));
}
inline Eigen::Matrix3d rand_rot(std::mt19937& g) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond qt(n(g), n(g), n(g), n(g));
  qt.normalize();
  return qt.toRotationMatrix();
}

/// 10 parameters of a random physically consistent body (mass 0.5..3 kg, CoM within
/// 0.2 m, principal moments obeying the triangle inequality, random orientation).
inline rac::Params10 rand_inertia(std::mt19937& g) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double m = 0.5 + 2.5 * u(g);
  const Eigen::Vector3d c = rand_vec(g, -0.2, 0.2);
  const Eigen::Vector3d d = rand_vec(g, 0.01, 0.1);  // second moments of the mass distribution
  const Eigen::Vector3d pm(d[1] + d[2], d[0] + d[2], d[0] + d[1]);
  const Eigen::Matrix3d Rb = rand_rot(g);
  const Eigen::Matrix3d Ic = m * Rb * pm.asDiagonal() * Rb.transpose();
  const Eigen::Matrix3d S = rac::spatial::skew(c);
  rac::spatial::Inertia I;
  I.m = m;
  I.h = m * c;
  I.I = Ic + m * S.transpose() * S;
  return rac::spatial::to_parameters(I);
}

/// A random N-joint chain; `prismatic_share` of the joints are prismatic.
inline ChainDescription random_chain(int n, unsigned seed, double prismatic_share = 0.3) {
  std::mt19937 g(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  ChainDescription d;
  d.name = "random" + std::to_string(n);
  d.gravity = rand_vec(g, -10.0, 10.0);
  for (int i = 0; i < n; ++i) {
    JointDescription j;
    j.name = "joint" + std::to_string(i + 1);
    j.link = "link" + std::to_string(i + 1);
    j.type = (u(g) < prismatic_share) ? rac::JointType::prismatic : rac::JointType::revolute;
    j.placement.R = rand_rot(g);
    j.placement.p = rand_vec(g, -0.4, 0.4);
    j.axis = rand_vec(g, -1.0, 1.0).normalized();
    j.inertia = rand_inertia(g);
    j.lower = -2.5;
    j.upper = 2.5;
    j.velocity = 3.0;
    j.effort = 100.0;
    j.damping = 0.1 * u(g);
    j.friction = 0.2 * u(g);
    d.joints.push_back(j);
  }
  d.tip.R = rand_rot(g);
  d.tip.p = rand_vec(g, -0.2, 0.2);
  return d;
}

/// Point mass m at c (in the link frame): [m, m c, m S(c)^T S(c)].
inline rac::Params10 point_mass(double m, const Eigen::Vector3d& c) {
  rac::spatial::Inertia I;
  I.m = m;
  I.h = m * c;
  const Eigen::Matrix3d S = rac::spatial::skew(c);
  I.I = m * S.transpose() * S;
  return rac::spatial::to_parameters(I);
}

/// The paper's two-link arm: joints about z, link i along its frame's x axis,
/// point masses at the link ends, gravity (0, -g, 0), tip at the end of link 2.
inline ChainDescription two_link_chain(const rac::ArmParameters& p) {
  ChainDescription d;
  d.name = "two_link";
  d.gravity = Eigen::Vector3d(0.0, -p.g, 0.0);
  JointDescription j1, j2;
  j1.name = "joint1";
  j1.link = "link1";
  j1.inertia = point_mass(p.m1, Eigen::Vector3d(p.l1, 0.0, 0.0));
  j2.name = "joint2";
  j2.link = "link2";
  j2.placement.p = Eigen::Vector3d(p.l1, 0.0, 0.0);
  j2.inertia = point_mass(p.m2, Eigen::Vector3d(p.l2, 0.0, 0.0));
  d.joints = {j1, j2};
  d.tip.p = Eigen::Vector3d(p.l2, 0.0, 0.0);
  return d;
}

template <int N>
struct State {
  rac::JointVec<N> q, qd, v, a;
};

template <int N>
inline State<N> random_state(std::mt19937& g) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  State<N> s;
  for (int i = 0; i < N; ++i) {
    s.q[i] = 3.0 * u(g);
    s.qd[i] = 2.0 * u(g);
    s.v[i] = 2.0 * u(g);
    s.a[i] = 2.0 * u(g);
  }
  return s;
}

/// |a - b| / max(|b|, 1) (norms).
template <typename A, typename B>
inline double rel_err(const A& a, const B& b) {
  return (a - b).norm() / std::max(b.norm(), 1.0);
}

}  // namespace rac_chain_test

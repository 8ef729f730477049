// bench/bench_pinocchio.cpp: the same two-link arm in Pinocchio (C++), timed in the
// same run as rac's closed-form model terms. Built only when pinocchio is found. Each
// Pinocchio call and its rac peer are timed interleaved (rounds of Pinocchio | rac,
// --rounds N, default 16; bench/report.py takes the ratio per round).
//
//   rac_bench_pinocchio [--out FILE.json] [--calls N] [--quick]
//
// Model: two revolute-Z joints, the second at (l1, 0, 0) in the first link's frame;
// point masses (zero rotational inertia) at the link tips; gravity (0, -g, 0).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/regressor.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include "harness.hpp"
#include "json_out.hpp"
#include "rac/rac.hpp"

#ifndef RAC_BENCH_FLAGS
#define RAC_BENCH_FLAGS "unknown"
#endif

using rac_bench::do_not_optimize;
using rac_bench::Harness;
using rac_bench::Result;

namespace {

pinocchio::Model two_link(const rac::ArmParameters& a) {
  pinocchio::Model model;
  using SE3 = pinocchio::SE3;
  const auto j1 = model.addJoint(0, pinocchio::JointModelRZ(), SE3::Identity(), "q1");
  model.appendBodyToJoint(j1, pinocchio::Inertia(a.m1, Eigen::Vector3d(a.l1, 0, 0), Eigen::Matrix3d::Zero()),
                          SE3::Identity());
  const auto j2 = model.addJoint(j1, pinocchio::JointModelRZ(), SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(a.l1, 0, 0)),
                                 "q2");
  model.appendBodyToJoint(j2, pinocchio::Inertia(a.m2, Eigen::Vector3d(a.l2, 0, 0), Eigen::Matrix3d::Zero()),
                          SE3::Identity());
  model.gravity.linear(Eigen::Vector3d(0, -a.g, 0));
  return model;
}

}  // namespace

int main(int argc, char** argv) {
  const rac_bench::Options opt = rac_bench::parse_options(argc, argv);
  if (opt.exit_code >= 0) return opt.exit_code;
  const long calls = opt.calls, warmup = opt.warmup;
  const std::string& out = opt.out;
  const std::string& command = opt.command;
  const rac::ArmParameters arm = rac::table1_arm();
  const rac::Vec5 th = rac::theta(arm);
  pinocchio::Model model = two_link(arm);
  pinocchio::Data data(model);

  // Agreement first: M and G at a few configurations.
  double dM = 0, dG = 0, dC = 0;
  for (int k = 0; k < 100; ++k) {
    const Eigen::Vector2d q(std::sin(0.37 * k) * 3, std::cos(0.71 * k) * 3), v(std::sin(1.3 * k), std::cos(0.4 * k));
    const rac::Trig t = rac::trig(q);
    pinocchio::crba(model, data, q);
    Eigen::Matrix2d M = data.M;
    M.triangularView<Eigen::StrictlyLower>() = M.transpose().triangularView<Eigen::StrictlyLower>();
    dM = std::max(dM, (M - rac::mass_matrix(th, t)).cwiseAbs().maxCoeff());
    pinocchio::computeGeneralizedGravity(model, data, q);
    dG = std::max(dG, (data.g - rac::gravity(th, t)).cwiseAbs().maxCoeff());
    pinocchio::computeCoriolisMatrix(model, data, q, v);
    dC = std::max(dC, (data.C * v - rac::coriolis_matrix(th, t, v) * v).cwiseAbs().maxCoeff());
  }
  std::printf("Pinocchio %s vs rac: max |dM| %.3g, max |dG| %.3g, max |C v - C_rac v| %.3g\n", PINOCCHIO_VERSION, dM,
              dG, dC);

  Harness h;
  std::vector<Result> rs;
  std::vector<Eigen::Vector2d> qs, vs;
  for (int k = 0; k < 1024; ++k) {
    qs.emplace_back(std::sin(0.37 * k) * 3, std::cos(0.71 * k) * 3);
    vs.emplace_back(std::sin(1.3 * k), std::cos(0.4 * k));
  }
  std::size_t i = 0;
  double fb = 0;
  auto q_next = [&] {
    Eigen::Vector2d q = qs[i & 1023];
    q[0] += 0.0 * fb;
    return q;
  };
  // Each Pinocchio call and its rac peer timed interleaved: rounds of Pinocchio | rac.
  auto pair = [&](const char* pn, auto&& pb, const char* rn, auto&& rb) {
    auto fp = [&] {
      pb();
      ++i;
    };
    auto fr = [&] {
      rb();
      ++i;
    };
    const auto v = h.run_interleaved({{"pinocchio", pn}, {"rac", rn}}, opt.rounds, calls, warmup, {}, fp, fr);
    rs.insert(rs.end(), v.begin(), v.end());
  };
  pair(
      "crba (M)",
      [&] {
        pinocchio::crba(model, data, q_next());
        fb = data.M(0, 0);
        do_not_optimize(data.M);
      },
      "mass_matrix",
      [&] {
        const rac::Mat2 M = rac::mass_matrix(th, rac::trig(q_next()));
        fb = M(0, 0);
        do_not_optimize(M);
      });
  pair(
      "computeCoriolisMatrix (C)",
      [&] {
        pinocchio::computeCoriolisMatrix(model, data, q_next(), vs[i & 1023]);
        fb = data.C(0, 0);
        do_not_optimize(data.C);
      },
      "coriolis_matrix",
      [&] {
        const rac::Mat2 C = rac::coriolis_matrix(th, rac::trig(q_next()), vs[i & 1023]);
        fb = C(0, 0);
        do_not_optimize(C);
      });
  pair(
      "computeGeneralizedGravity (G)",
      [&] {
        pinocchio::computeGeneralizedGravity(model, data, q_next());
        fb = data.g[0];
        do_not_optimize(data.g);
      },
      "gravity",
      [&] {
        const rac::Vec2 G = rac::gravity(th, rac::trig(q_next()));
        fb = G[0];
        do_not_optimize(G);
      });
  pair(
      "rnea (M a + C v + G, v = qd)",
      [&] {
        pinocchio::rnea(model, data, q_next(), vs[i & 1023], vs[(i + 1) & 1023]);
        fb = data.tau[0];
        do_not_optimize(data.tau);
      },
      "inverse_dynamics",
      [&] {
        const rac::Vec2 tau = rac::inverse_dynamics(th, rac::trig(q_next()), vs[i & 1023], vs[i & 1023], vs[(i + 1) & 1023]);
        fb = tau[0];
        do_not_optimize(tau);
      });
  pair(
      "computeJointTorqueRegressor",
      [&] {
        pinocchio::computeJointTorqueRegressor(model, data, q_next(), vs[i & 1023], vs[(i + 1) & 1023]);
        fb = data.jointTorqueRegressor(0, 0);
        do_not_optimize(data.jointTorqueRegressor);
      },
      "regressor (Table 3)",
      [&] {
        const rac::Mat25 Y = rac::regressor(rac::trig(q_next()), vs[i & 1023], vs[(i + 1) & 1023]);
        fb = Y(0, 0);
        do_not_optimize(Y);
      });

  if (!out.empty()) {
    char agree[160];
    std::snprintf(agree, sizeof agree, "; agreement max |dM| %.1e, max |dG| %.1e, max |dCv| %.1e", dM, dG, dC);
    const std::string variant = std::string("pinocchio ") + PINOCCHIO_VERSION + agree;
    if (!rac_bench::write_json(out, RAC_BENCH_FLAGS, variant, h, rs, command)) return 1;
    std::printf("wrote %s\n", out.c_str());
  }
  return 0;
}

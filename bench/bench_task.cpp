// bench/bench_task.cpp: the controller step of the task scenarios (issue 10, speed).
//
//   rac_bench_task [--out FILE.json] [--calls N] [--quick]
//
// Groups (all in one run, same harness as bench_latency.cpp: batch medians, single-call
// tails, malloc counted during the timed loops):
//  - panda_payload/rac: TaskController<ChainModel<7>, Position3> built from
//    rac::panda_payload_scenario() (so the bench follows the shipped configuration:
//    nominal = URDF x nominal_scale, unknown = the scenario's, gains, posture, ...).
//  - panda_payload/pinocchio (only when built with RAC_BENCH_WITH_PINOCCHIO): the same
//    step assembled from Pinocchio calls on the same URDF (python/rac/data/robots/panda.urdf,
//    fingers locked at 0 as rac does, inertias x nominal_scale): crba,
//    computeCoriolisMatrix, computeGeneralizedGravity, computeJointTorqueRegressor
//    (its last joint's 10 columns times the payload map T), the frame Jacobian and its
//    time variation (LOCAL_WORLD_ALIGNED), plus the same small linear algebra (damped
//    pseudo-inverse, null-space term, sliding variable, robust term, adaptation update,
//    projection, torque clip). Checked against rac's step before timing.
//    And the lean step a careful Pinocchio user writes (PinocchioPandaStep, lean):
//    two rnea passes (polarisation: M qdd_p + C(q, qd) qd_p + g exactly) and the tip
//    body's jointBodyRegressor of both passes (the Slotine-Li W's 10 columns), no M, no
//    C, no 7 x 70 regressor. rac's step and the two peers are timed interleaved (rounds
//    of rac | assembled | lean, --rounds N, default 16; report.py takes the ratios per
//    round).
//  - panda_payload/pieces: the parts of rac's step timed alone (where the time goes).
//  - panda_payload/identifier: LoadIdentifier<7>::update on the 10 s run's own rows in
//    sequence (payload block closed, then open at the load event), and with the block open.
//  - panda_payload/plant, closed_loop_10s: the plant's aba and friction per RK4 stage, and
//    the whole 10 s loop ChainTaskSimulation::run (what rac.simulate('panda_payload') runs).
//  - ur5_pose/rac: TaskController<ChainModel<6>, Pose6> from rac::ur5_pose_scenario().
//  - two_link: rac::Controller (paper configuration, with and without the V diagnostic,
//    boundary layer) and, when the headers have it, TaskController<TwoLinkModel,
//    PlanarPosition> on the same inputs. This group alone compiles against older
//    headers (RAC_BENCH_TWO_LINK_ONLY, e.g. commit e990982's cpp/include) so that the
//    same source measures the two-link step before and after the generic controller;
//    bench/report.py --interleave runs such binaries A B A B ... (bench/README.md).
//
// Inputs: 1024 states and references sampled from the scenario's own 10 s closed loop,
// cycled; each call's torque feeds the next input (x + 0.0 * tau) so calls cannot be
// elided or overlapped; the controller is reset every 1024 calls (P_hat stays on the
// sampled trajectory's scale), for the Pinocchio step too.
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "harness.hpp"
#include "json_out.hpp"
#include "rac/rac.hpp"

#if !defined(RAC_BENCH_TWO_LINK_ONLY)
#include "rac/chain/chain.hpp"
#include "rac/task/scenarios.hpp"
#endif
#if defined(__has_include)
#if __has_include("rac/task/two_link_controller.hpp")
#include "rac/task/two_link_controller.hpp"
#define RAC_BENCH_HAVE_TASK_TWO_LINK 1
#endif
#endif

#if defined(RAC_BENCH_WITH_PINOCCHIO) && !defined(RAC_BENCH_TWO_LINK_ONLY)
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/algorithm/regressor.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/parsers/urdf.hpp>
#endif

#ifndef RAC_BENCH_FLAGS
#define RAC_BENCH_FLAGS "unknown"
#endif
#ifndef RAC_BENCH_VARIANT
#define RAC_BENCH_VARIANT "default"
#endif

using rac_bench::do_not_optimize;
using rac_bench::Harness;
using rac_bench::Result;

namespace {

constexpr std::size_t kInputs = 1024;  // power of two (mask)
constexpr std::size_t kMask = kInputs - 1;

// ---- two-link: rac::Controller (any version) and TaskController<TwoLinkModel, PlanarPosition> ----

struct TwoLinkInputs {
  std::vector<rac::Measurement> m;
  std::vector<rac::Reference> r;
};

TwoLinkInputs two_link_inputs() {
  const rac::Scenario sc = rac::paper_scenario();
  const rac::SimulationLog L = rac::simulate(sc);
  TwoLinkInputs in;
  const std::size_t stride = (L.n - 1) / kInputs;
  for (std::size_t i = 0; i < kInputs; ++i) {
    const std::size_t k = i * stride;
    rac::Measurement m;
    m.q = rac::Vec2(L.q[2 * k], L.q[2 * k + 1]);
    m.qd = rac::Vec2(L.qd[2 * k], L.qd[2 * k + 1]);
    m.X = rac::Vec2(L.X[2 * k], L.X[2 * k + 1]);
    in.m.push_back(m);
    in.r.push_back(sc.path(L.t[k]));
  }
  return in;
}

void bench_two_link(Harness& h, std::vector<Result>& rs, long calls, long warmup) {
  const TwoLinkInputs in = two_link_inputs();
  rac::ControllerConfig paper = rac::paper_scenario().controller;
  paper.has_true_parameters = true;  // as the paper scenario: V of eq. (28) computed in step()
  rac::ControllerConfig no_v = paper;
  no_v.has_true_parameters = false;
  rac::ControllerConfig bl = no_v;
  bl.robust_mode = rac::RobustMode::boundary_layer;
  struct Case {
    const char* name;
    const rac::ControllerConfig* cfg;
    const char* note;
  };
  const Case cases[] = {
      {"paper (V diagnostic on)", &paper, "paper_scenario().controller, has_true_parameters = true: step() computes V"},
      {"paper, no V diagnostic", &no_v, "has_true_parameters = false"},
      {"paper, boundary layer, no V", &bl, "u_r = rho Z / max(|Z|, eps), has_true_parameters = false"},
  };
  for (const Case& c : cases) {
    rac::Controller ctrl(*c.cfg);
    std::size_t i = 0;
    double fb = 0.0;
    auto f = [&] {
      if ((i & kMask) == 0) ctrl.reset();
      rac::Measurement m = in.m[i & kMask];
      m.qd[0] += 0.0 * fb;
      const rac::ControlOutput& o = ctrl.step(m, in.r[i & kMask]);
      fb = o.tau[0] + o.tau[1];
      do_not_optimize(o);
      ++i;
    };
    rs.push_back(h.run("two_link/Controller", c.name, f, calls, warmup, c.note));
  }
#ifdef RAC_BENCH_HAVE_TASK_TWO_LINK
  // The generic controller: V is never computed in step() (lyapunov() on demand).
  std::vector<rac::TaskReference> tr;
  std::vector<rac::ArmMeasurement<2>> tm;
  for (std::size_t k = 0; k < kInputs; ++k) {
    tr.push_back(rac::task_reference(in.r[k]));
    rac::ArmMeasurement<2> m;
    m.q = in.m[k].q;
    m.qd = in.m[k].qd;
    m.has_position = true;
    m.position.head<2>() = in.m[k].X;
    tm.push_back(m);
  }
  const Case tcases[] = {
      {"paper", &no_v, "TaskController<TwoLinkModel, PlanarPosition> from paper_scenario().controller"},
      {"paper, boundary layer", &bl, "the same, u_r = rho Z / max(|Z|, eps)"},
  };
  for (const Case& c : tcases) {
    rac::TwoLinkTaskController ctrl = rac::make_two_link_task_controller(*c.cfg);
    std::size_t i = 0;
    double fb = 0.0;
    auto f = [&] {
      if ((i & kMask) == 0) ctrl.reset();
      rac::ArmMeasurement<2> m = tm[i & kMask];
      m.qd[0] += 0.0 * fb;
      const auto& o = ctrl.step(m, tr[i & kMask]);
      fb = o.tau[0] + o.tau[1];
      do_not_optimize(o);
      ++i;
    };
    rs.push_back(h.run("two_link/TaskController", c.name, f, calls, warmup, c.note));
  }
#endif
}

#if !defined(RAC_BENCH_TWO_LINK_ONLY)

// ---- chain scenarios ---------------------------------------------------------------------

template <int N>
struct ChainInputs {
  std::vector<rac::ArmMeasurement<N>> m;
  std::vector<rac::TaskReference> r;
};

/// 1024 states of the scenario's own closed loop (rac::ChainTaskSimulation).
template <int N, template <class> class TaskT>
ChainInputs<N> chain_inputs(const rac::ChainTaskScenario<N, TaskT>& sc, std::string& note) {
  rac::ChainTaskSimulation<N, TaskT> sim(sc);
  const rac::ChainTaskLog& L = sim.run();
  char b[200];
  std::snprintf(b, sizeof b, "%s: inputs from its closed loop (%zu rows, diverged %d, status bits 0x%x)",
                sc.name.c_str(), L.n, int(L.diverged), unsigned(L.status_union));
  note += std::string(note.empty() ? "" : "; ") + b;
  ChainInputs<N> in;
  const std::size_t stride = std::max<std::size_t>(1, (L.n - 1) / kInputs);
  for (std::size_t i = 0; i < kInputs; ++i) {
    const std::size_t k = std::min(L.n - 1, i * stride);
    rac::ArmMeasurement<N> m;
    for (int j = 0; j < N; ++j) {
      m.q[j] = L.q[N * k + j];
      m.qd[j] = L.qd[N * k + j];
    }
    in.m.push_back(m);
    in.r.push_back(sc.path(L.t[k]));
  }
  return in;
}

template <int N, template <class> class TaskT>
void bench_chain_step(const std::string& group, const rac::ChainTaskScenario<N, TaskT>& sc,
                      const ChainInputs<N>& in, Harness& h, std::vector<Result>& rs, long calls, long warmup,
                      const std::string& note) {
  using Ctrl = rac::TaskController<rac::ChainModel<N>, TaskT>;
  Ctrl ctrl(rac::ChainModel<N>(rac::SerialChain<N>(sc.arm).scaled(sc.nominal_scale), sc.unknown), sc.controller);
  std::size_t i = 0;
  double fb = 0.0;
  auto f = [&] {
    if ((i & kMask) == 0) ctrl.reset();
    rac::ArmMeasurement<N> m = in.m[i & kMask];
    m.qd[0] += 0.0 * fb;
    const auto& o = ctrl.step(m, in.r[i & kMask]);
    fb = o.tau[0];
    do_not_optimize(o);
    ++i;
  };
  rs.push_back(h.run(group, "TaskController::step", f, calls, warmup, note));
}

/// The parts of the Panda step, each timed alone on the same inputs.
void bench_panda_pieces(const rac::PandaPayloadScenario& sc, const ChainInputs<7>& in, Harness& h,
                        std::vector<Result>& rs, long calls, long warmup) {
  using namespace rac;
  const SerialChain<7> nominal = SerialChain<7>(sc.arm).scaled(sc.nominal_scale);
  ChainModel<7> model(nominal, sc.unknown);
  ChainData<7> d;
  const ChainParams<7> theta = nominal.parameters();
  std::size_t i = 0;
  double fb = 0.0;
  JointVec<7> q;
  auto next = [&] {
    q = in.m[i & kMask].q;
    q[0] += 0.0 * fb;
  };
  auto bench = [&](const char* name, const char* note, auto&& body) {
    i = 0;
    auto f = [&] {
      next();
      body(in.m[i & kMask].qd);
      ++i;
    };
    rs.push_back(h.run("panda_payload/pieces", name, f, calls, warmup, note));
  };
  ChainJacobian<7> J, Jd;
  bench("tip_jacobian (FK + J)", "rac::tip_jacobian: forward kinematics and the 6 x 7 Jacobian",
        [&](const JointVec<7>&) {
          tip_jacobian(nominal, d, q, J);
          fb = J(0, 0);
          do_not_optimize(J);
        });
  bench("tip_jacobian_dot", "rac::tip_jacobian_dot from the poses of the last FK", [&](const JointVec<7>& qd) {
    tip_jacobian_dot(nominal, d, qd, Jd);
    fb = Jd(0, 0) * 1e-300;
    do_not_optimize(Jd);
  });
  bench("ChainModel::update", "tip_jacobian + tip_jacobian_dot", [&](const JointVec<7>& qd) {
    model.update(q, qd);
    fb = model.tip_jacobian()(0, 0);
    do_not_optimize(model);
  });
  DampedInverse<3, 7> inv;
  bench("DampedInverse<3,7>", "J^+ = J^T (J J^T + lambda^2 I)^-1, LLT of 3 x 3", [&](const JointVec<7>&) {
    const Eigen::Matrix<double, 3, 7> J3 = model.tip_jacobian().topRows<3>() + 0.0 * fb * Eigen::Matrix<double, 3, 7>::Ones();
    inv.compute(J3, sc.controller.singular_threshold, sc.controller.damping);
    fb = inv.Jp(0, 0);
    do_not_optimize(inv);
  });
  bench("rnea_slotine_li", "M_k a + C_k(q, qd) v + g_k in one pass (FK included)", [&](const JointVec<7>& qd) {
    const JointVec<7> t = rnea_slotine_li(nominal, d, theta, q, qd, qd, qd);
    fb = t[0];
    do_not_optimize(t);
  });
  Eigen::Matrix<double, 7, 10> Yb;
  bench("regressor_block (last link)", "Y_sl's last 10 columns from the pass of rnea_slotine_li",
        [&](const JointVec<7>&) {
          task_detail::regressor_block(nominal, d, 6, Yb);
          fb = Yb(0, 0) * 1e-300;
          do_not_optimize(Yb);
        });
  const Eigen::Matrix<double, 10, 10> T = model.payload_map();
  Eigen::Matrix<double, 7, 10> W;
  bench("W = Y_block T", "7 x 10 times 10 x 10", [&](const JointVec<7>&) {
    W.noalias() = Yb * T;
    Yb(0, 0) += 0.0 * W(0, 0);
    fb = W(0, 0) * 1e-300;
    do_not_optimize(W);
  });
  typename ChainModel<7>::Regressor Wd(7, model.num_parameters());
  bench("ChainModel update + dynamics", "update, then tau_nominal and W (the model part of the step)",
        [&](const JointVec<7>& qd) {
          model.update(q, qd);
          JointVec<7> tn;
          model.dynamics(qd, qd, tn, &Wd);
          fb = tn[0];
          do_not_optimize(tn);
          do_not_optimize(Wd);
        });
}

/// The load identifier (rac/adaptation/load_identifier.hpp) as the closed loop calls it:
/// the 10 s run's own rows (q_k, qd_k and the torque held since t_{k-1}) in sequence,
/// cycled, reset at the start of each cycle; the payload block opens at the load event
/// (4.01 s), so ~40 % of the calls are the closed-block step. A second row with the
/// payload block open from the start (start_unloaded = false): the full P = 31 step.
void bench_panda_identifier(const rac::PandaPayloadScenario& sc, Harness& h, std::vector<Result>& rs, long calls,
                            long warmup) {
  using namespace rac;
  ChainTaskSimulation<7, Position3> sim(sc);
  const ChainTaskLog& L = sim.run();
  const std::size_t n = L.n;
  std::vector<JointVec<7>> q(n), qd(n), tau_prev(n);
  for (std::size_t k = 0; k < n; ++k)
    for (int j = 0; j < 7; ++j) {
      q[k][j] = L.q[7 * k + j];
      qd[k][j] = L.qd[7 * k + j];
      tau_prev[k][j] = k > 0 ? L.tau[7 * (k - 1) + j] : 0.0;
    }
  auto row = [&](const char* name, const adaptation::LoadIdentifierConfig& cfg, const char* note) {
    adaptation::LoadIdentifier<7> id(sc.nominal_model(), cfg);
    std::size_t k = 0;
    double fb = 0.0;
    auto f = [&] {
      if (k == n) k = 0;
      if (k == 0) id.reset();
      JointVec<7> qk = q[k];
      qk[0] += 0.0 * fb;
      fb = id.update(qk, qd[k], tau_prev[k]) ? 1.0 : id.estimate()[0];
      do_not_optimize(id);
      ++k;
    };
    rs.push_back(h.run("panda_payload/identifier", name, f, calls, warmup, note));
  };
  row("LoadIdentifier<7>::update", sc.identifier,
      "the 10 s panda_payload run's rows in sequence (payload block closed until the event at 4.01 s)");
  adaptation::LoadIdentifierConfig open = sc.identifier;
  open.start_unloaded = false;
  row("LoadIdentifier<7>::update, payload block open", open,
      "the same rows, start_unloaded = false: every call is the full P = 31 step");
}

/// Where the time of the closed loop goes (rac.simulate('panda_payload') from Python
/// is this loop plus set-up and array copies): the plant's forward dynamics and friction
/// per RK4 stage, and the whole 10 s loop (ChainTaskSimulation::run, the shipped scenario).
void bench_panda_loop(const rac::PandaPayloadScenario& sc, const ChainInputs<7>& in, Harness& h,
                      std::vector<Result>& rs, long calls, long warmup, long loops) {
  using namespace rac;
  const SerialChain<7> truth(sc.arm);
  ChainData<7> d;
  const ChainParams<7> theta = truth.parameters();
  std::size_t i = 0;
  double fb = 0.0;
  auto f = [&] {
    JointVec<7> q = in.m[i & kMask].q;
    q[0] += 0.0 * fb;
    const JointVec<7> qdd = aba(truth, d, theta, q, in.m[i & kMask].qd, JointVec<7>(JointVec<7>::Constant(1.0)));
    fb = qdd[0];
    do_not_optimize(qdd);
    ++i;
  };
  rs.push_back(h.run("panda_payload/plant", "aba (one RK4 stage; 4 per substep)", f, calls, warmup,
                     "rac::aba on the true arm, 7 joints"));
  i = 0;
  auto g = [&] {
    const JointVec<7>& qd = in.m[i & kMask].qd;
    JointVec<7> tf = friction_torque(truth, qd, 0.0);
    for (int j = 0; j < 7; ++j)
      tf[j] -= sc.friction.viscous[j] * qd[j] + sc.friction.coulomb[j] * std::tanh((qd[j] + 0.0 * fb) / sc.friction.eps);
    fb = tf[0] * 1e-300;
    do_not_optimize(tf);
    ++i;
  };
  rs.push_back(h.run("panda_payload/plant", "friction (one RK4 stage: 7 tanh)", g, calls, warmup,
                     "the scenario's viscous + Coulomb tanh friction, as chain_simulation.hpp's accel()"));
  ChainTaskSimulation<7, Position3> sim(sc);  // allocates the log; run() does not
  auto r = [&] { do_not_optimize(sim.run()); };
  rs.push_back(h.run_long("panda_payload/closed_loop_10s", "ChainTaskSimulation::run", r, std::min(loops, 30L), 2,
                          "10 s at 1 kHz: 10001 controller steps, 10000 RK4 steps of the arm (4 aba each), every sample logged"));
}

#if defined(RAC_BENCH_WITH_PINOCCHIO)

/// The Panda step of TaskController<ChainModel<7>, Position3> (rac/task/controller.hpp),
/// from Pinocchio calls and the same small linear algebra, two ways:
///
///  - assembled (lean = false): the terms one by one, as the step's equation reads:
///    crba (M), computeCoriolisMatrix (C), computeGeneralizedGravity (g),
///    computeJointTorqueRegressor(q, qd, qdd_p) (the full 7 x 70 regressor, of which the
///    last joint's 10 columns are used; one velocity, so Y(q, qd, qdd_p), not the law's
///    Slotine-Li W(q, qd, qd_p, qdd_p)), then tau = M qdd_p + C qd_p + g;
///  - lean (lean = true): what a careful Pinocchio user writes for the quantities the
///    step needs, tau_n = M qdd_p + C(q, qd) qd_p + g and the tip body's 10 columns of
///    the Slotine-Li regressor W(q, qd, qd_p, qdd_p), with no M, no C and no 7 x 70
///    regressor. C(q, qd) v is the symmetric (Christoffel) bilinear form B(qd, v) whose
///    diagonal B(u, u) = C(q, u) u is what rnea adds, so (polarisation) with
///    u+ = (qd + qd_p) / 2, u- = (qd - qd_p) / 2:
///      rnea(q, u+, qdd_p) - rnea_{g = 0}(q, u-, 0)
///        = M qdd_p + B(u+, u+) - B(u-, u-) + g = M qdd_p + C(q, qd) qd_p + g,
///    two rnea passes, the second on a copy of the model with zero gravity (so g is not
///    subtracted away). The same identity holds for the regressor, column by column: the
///    tip body's block is J_7^T Y_b, J_7 the LOCAL Jacobian of the tip body's joint (a
///    leaf: its inertial force reaches joint j only through S_j^T X^*, i.e. J_7^T), and
///    Y_b = jointBodyRegressor after the first pass (body velocity and gravity-including
///    acceleration of u+) minus jointBodyRegressor after the second (u-, no gravity).
///    This is exact (checked below against rac's W and tau_n at v != qd to ~1e-15), so
///    the lean step computes the same torque as rac's, where the assembled one differs
///    by its one-velocity regressor.
struct PinocchioPandaStep {
  using Vec7 = Eigen::Matrix<double, 7, 1>;
  using Mat7 = Eigen::Matrix<double, 7, 7>;
  using Vec10 = Eigen::Matrix<double, 10, 1>;
  using Mat10 = Eigen::Matrix<double, 10, 10>;
  using Mat37 = Eigen::Matrix<double, 3, 7>;
  using Mat73 = Eigen::Matrix<double, 7, 3>;

  const pinocchio::Model& pm;
  pinocchio::Data pd;
  pinocchio::FrameIndex tip;
  rac::PandaPayloadScenario::Config cfg;
  Mat10 T;
  bool lean;
  pinocchio::Model pm0;  ///< lean: the model with zero gravity (the second rnea pass)
  pinocchio::Data pd0;
  pinocchio::JointIndex jtip;  ///< the tip frame's joint (the payload's body)
  Vec10 P_hat, P_hat0, Gamma_diag;
  Eigen::Matrix<double, 6, 7> J6, dJ6, J7;
  Mat7 M;
  Eigen::Matrix<double, 7, 10> W;
  Eigen::Matrix<double, 6, 10> Yb;
  Vec7 tau;

  PinocchioPandaStep(const pinocchio::Model& model, pinocchio::FrameIndex tip_frame,
                     const rac::PandaPayloadScenario::Config& c, const Mat10& payload_map, bool lean_step = false)
      : pm(model), pd(model), tip(tip_frame), cfg(c), T(payload_map), lean(lean_step), pm0(model),
        pd0((pm0.gravity.setZero(), pm0)), jtip(model.frames[tip_frame].parentJoint) {
    P_hat0 = cfg.P_hat0;
    Gamma_diag = cfg.Gamma.diagonal();
    reset();
    J6.setZero();
    dJ6.setZero();
    J7.setZero();
  }
  void reset() { P_hat = P_hat0; }

  /// Lean: tau = M a + C(q, qd) v + g and W = the tip body's Slotine-Li columns x T, by
  /// two rnea passes; needs the joint Jacobians of q (computeJointJacobians or
  /// computeJointJacobiansTimeVariation) in pd.
  void lean_dynamics(const Vec7& q, const Vec7& qd, const Vec7& v, const Vec7& a) {
    pinocchio::getJointJacobian(pm, pd, jtip, pinocchio::LOCAL, J7);
    tau = pinocchio::rnea(pm, pd, q, 0.5 * (qd + v), a);
    Yb = pinocchio::jointBodyRegressor(pm, pd, jtip);
    tau -= pinocchio::rnea(pm0, pd0, q, 0.5 * (qd - v), Vec7::Zero());
    Yb -= pinocchio::jointBodyRegressor(pm0, pd0, jtip);
    const Eigen::Matrix<double, 6, 10> YbT = Yb * T;
    W.noalias() = J7.transpose() * YbT;
  }

  const Vec7& step(const rac::ArmMeasurement<7>& m, const rac::TaskReference& r) {
    const Vec7& q = m.q;
    const Vec7& qd = m.qd;
    // Kinematics: joint placements, Jacobians and their time variation in one pass.
    pinocchio::computeJointJacobiansTimeVariation(pm, pd, q, qd);
    pinocchio::updateFramePlacement(pm, pd, tip);
    pinocchio::getFrameJacobian(pm, pd, tip, pinocchio::LOCAL_WORLD_ALIGNED, J6);
    pinocchio::getFrameJacobianTimeVariation(pm, pd, tip, pinocchio::LOCAL_WORLD_ALIGNED, dJ6);
    const Mat37 J = J6.topRows<3>();
    const Mat37 Jd = dJ6.topRows<3>();
    const Eigen::Vector3d p = pd.oMf[tip].translation();
    // Task terms (Position3).
    const Eigen::Vector3d X_dot = J * qd;
    const Eigen::Vector3d e = r.p - p;
    const Eigen::Vector3d e_dot = r.p_dot - X_dot;
    const Eigen::Vector3d X_dot_p = cfg.alpha * e + r.p_dot;
    const Eigen::Vector3d X_ddot_p = cfg.alpha * e_dot + r.p_ddot;
    // Damped pseudo-inverse (rac/task/damped_inverse.hpp's rule).
    Eigen::Matrix3d A = J * J.transpose();
    Eigen::LLT<Eigen::Matrix3d> llt(A);
    double det = 0.0;
    if (llt.info() == Eigen::Success) {
      det = llt.matrixLLT()(0, 0) * llt.matrixLLT()(1, 1) * llt.matrixLLT()(2, 2);
      det *= det;
    }
    const double w = std::sqrt(std::max(det, 0.0));
    if (!(w >= cfg.singular_threshold)) {
      const double rr = w / cfg.singular_threshold;
      A.diagonal().array() += cfg.damping * cfg.damping * (1.0 - rr * rr);
      llt.compute(A);
    }
    const Eigen::Matrix3d A_inv = llt.solve(Eigen::Matrix3d::Identity());
    const Mat73 Jp = J.transpose() * A_inv;
    // Null-space posture, qd_p, qdd_p (eqs. 14-15 with the exact derivative), Z_q.
    const Vec7 qd0 = cfg.posture_gain * (cfg.q_posture - q);
    const Eigen::Vector3d wv = X_dot_p - J * qd0;
    const Vec7 qd_p = Jp * wv + qd0;
    const Vec7 y = Jd.transpose() * (A_inv * wv) - cfg.posture_gain * qd;
    const Vec7 qdd_p = Jp * (X_ddot_p - Jd * qd_p) + (y - Jp * (J * y));
    const Vec7 Z_q = qd_p - qd;
    // Dynamics of the nominal model.
    if (lean) {
      lean_dynamics(q, qd, qd_p, qdd_p);
    } else {
      pinocchio::crba(pm, pd, q);
      M = pd.M;
      M.triangularView<Eigen::StrictlyLower>() = M.transpose().triangularView<Eigen::StrictlyLower>();
      pinocchio::computeCoriolisMatrix(pm, pd, q, qd);
      pinocchio::computeGeneralizedGravity(pm, pd, q);
      pinocchio::computeJointTorqueRegressor(pm, pd, q, qd, qdd_p);
      W.noalias() = pd.jointTorqueRegressor.rightCols<10>() * T;
      tau.noalias() = M * qdd_p;
      tau.noalias() += pd.C * qd_p;
      tau += pd.g;
    }
    if (cfg.K_full) tau.noalias() += cfg.K_matrix * Z_q;
    else tau += cfg.K.cwiseProduct(Z_q);
    tau.noalias() += J.transpose() * e;
    tau.noalias() += W * P_hat;
    const double n = Z_q.norm();
    tau += (cfg.rho / std::max(n, cfg.boundary_layer)) * Z_q;  // boundary layer (the scenario's)
    // Adaptation: explicit Euler, box projection; torque clip.
    const Vec10 P_dot = Gamma_diag.cwiseProduct(W.transpose() * Z_q);
    P_hat = (P_hat + cfg.dt * P_dot).cwiseMax(cfg.P_min.head<10>()).cwiseMin(cfg.P_max.head<10>());
    tau = tau.cwiseMax(-cfg.tau_max).cwiseMin(cfg.tau_max);
    return tau;
  }
};

/// Pinocchio's model of the shipped Panda URDF (fingers locked at 0), inertias x s.
pinocchio::Model pinocchio_panda(double s) {
  pinocchio::Model full;
  pinocchio::urdf::buildModel(RAC_SHIPPED_PANDA_URDF, full);
  std::vector<pinocchio::JointIndex> lock{full.getJointId("panda_finger_joint1"),
                                          full.getJointId("panda_finger_joint2")};
  pinocchio::Model m = pinocchio::buildReducedModel(full, lock, pinocchio::neutral(full));
  for (std::size_t j = 1; j < m.inertias.size(); ++j) {
    const pinocchio::Inertia& I = m.inertias[j];
    m.inertias[j] = pinocchio::Inertia(s * I.mass(), I.lever(), s * I.inertia().matrix());
  }
  return m;
}

/// The Panda step of rac against the two Pinocchio steps (assembled, lean), checked
/// against each other first, then timed interleaved (rounds of rac | assembled | lean).
void bench_panda_pinocchio(const rac::PandaPayloadScenario& sc, const ChainInputs<7>& in, Harness& h,
                           std::vector<Result>& rs, long calls, long warmup, int rounds, std::string& notes) {
  using namespace rac;
  const pinocchio::Model pm = pinocchio_panda(sc.nominal_scale);
  const pinocchio::FrameIndex tip = pm.getFrameId("panda_link8");
  const SerialChain<7> nominal = SerialChain<7>(sc.arm).scaled(sc.nominal_scale);
  TaskController<ChainModel<7>, Position3> ctrl(ChainModel<7>(nominal, sc.unknown), sc.controller);
  if (ctrl.num_parameters() != 10) {
    notes += "; pinocchio step skipped: the scenario's unknown part is not the 10 payload parameters";
    std::printf("pinocchio step skipped (num_parameters %d != 10)\n", ctrl.num_parameters());
    bench_chain_step("panda_payload/rac", sc, in, h, rs, calls, warmup,
                     "TaskController<ChainModel<7>, Position3> from rac::panda_payload_scenario()");
    return;
  }
  PinocchioPandaStep ps(pm, tip, sc.controller, ctrl.model().payload_map());
  PinocchioPandaStep lean(pm, tip, sc.controller, ctrl.model().payload_map(), true);

  // Agreement: the model terms on random states, then the steps side by side.
  std::mt19937 g(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  pinocchio::Data pd(pm);
  ChainData<7> cd;
  double eM = 0, eG = 0, eJ = 0, eJd = 0, eW = 0, eCv = 0, eLW = 0, eLT = 0;
  auto rel = [](const auto& a, const auto& b) { return (a - b).norm() / std::max(1.0, b.norm()); };
  for (int k = 0; k < 200; ++k) {
    JointVec<7> q, qd, v, a;
    for (int j = 0; j < 7; ++j) {
      q[j] = sc.q0[j] + 0.5 * u(g);
      qd[j] = u(g);
      v[j] = u(g);
      a[j] = u(g);
    }
    JointMat<7> M;
    crba(nominal, cd, q, M);
    pinocchio::crba(pm, pd, q);
    pd.M.triangularView<Eigen::StrictlyLower>() = pd.M.transpose().triangularView<Eigen::StrictlyLower>();
    eM = std::max(eM, rel(M, pd.M));
    eG = std::max(eG, rel(gravity_torque(nominal, cd, q), pinocchio::computeGeneralizedGravity(pm, pd, q)));
    ChainModel<7> cm(nominal, sc.unknown);
    cm.update(q, qd);
    Eigen::Matrix<double, 6, 7> J6 = Eigen::Matrix<double, 6, 7>::Zero(), dJ6 = J6;
    pinocchio::computeJointJacobiansTimeVariation(pm, pd, q, qd);
    pinocchio::updateFramePlacement(pm, pd, tip);
    pinocchio::getFrameJacobian(pm, pd, tip, pinocchio::LOCAL_WORLD_ALIGNED, J6);
    pinocchio::getFrameJacobianTimeVariation(pm, pd, tip, pinocchio::LOCAL_WORLD_ALIGNED, dJ6);
    eJ = std::max(eJ, rel(cm.tip_jacobian(), J6));
    eJd = std::max(eJd, rel(cm.tip_jacobian_dot(), dJ6));
    // W at v = qd (Slotine-Li's two velocities equal): Pinocchio's one-velocity regressor.
    JointVec<7> tn;
    ChainModel<7>::Regressor Wr(7, 10);
    cm.dynamics(qd, a, tn, &Wr);
    pinocchio::computeJointTorqueRegressor(pm, pd, q, qd, a);
    const Eigen::Matrix<double, 7, 10> Wp = pd.jointTorqueRegressor.rightCols<10>() * ps.T;
    eW = std::max(eW, rel(Wr, Wp));
    // The lean step's terms at v != qd: tau_n = M a + C(q, qd) v + g and W(q, qd, v, a).
    cm.dynamics(v, a, tn, &Wr);
    pinocchio::computeJointJacobians(pm, lean.pd, q);
    lean.lean_dynamics(q, qd, v, a);
    eLT = std::max(eLT, rel(tn, lean.tau));
    eLW = std::max(eLW, rel(Wr, lean.W));
    // C(q, qd) v: rac's Christoffel factorisation against Pinocchio's C.
    cm.dynamics(v, JointVec<7>::Zero(), tn, nullptr);
    pinocchio::computeCoriolisMatrix(pm, pd, q, qd);
    eCv = std::max(eCv, rel(JointVec<7>(tn - gravity_torque(nominal, cd, q)), JointVec<7>(pd.C * v)));
  }
  double eTau = 0, eTauLean = 0, eTauMax = 0;
  ctrl.reset();
  ps.reset();
  lean.reset();
  for (std::size_t k = 0; k < kInputs; ++k) {
    const auto& o = ctrl.step(in.m[k], in.r[k]);
    const JointVec<7> tp = ps.step(in.m[k], in.r[k]);
    const JointVec<7> tl = lean.step(in.m[k], in.r[k]);
    eTau = std::max(eTau, (o.tau - tp).norm());
    eTauLean = std::max(eTauLean, (o.tau - tl).norm());
    eTauMax = std::max(eTauMax, o.tau.norm());
  }
  char buf[900];
  std::snprintf(buf, sizeof buf,
                "Pinocchio %s vs rac on the shipped Panda URDF x %.2f, 200 random states (max relative): M %.1e, "
                "g %.1e, J %.1e, Jdot %.1e, W(v = qd) %.1e, C(q, qd) v %.1e; lean peer (two rnea + "
                "jointBodyRegressor) at v != qd: M a + C(q, qd) v + g %.1e, W(q, qd, v, a) %.1e; the steps over "
                "the 1024 inputs in sequence (each adapting its own P_hat): max |tau_rac - tau_pin| %.2e N m "
                "(assembled), %.2e N m (lean) (max |tau| %.1f N m)",
                PINOCCHIO_VERSION, sc.nominal_scale, eM, eG, eJ, eJd, eW, eCv, eLT, eLW, eTau, eTauLean, eTauMax);
  std::printf("%s\n", buf);
  notes += std::string("; ") + buf;

  // Timed interleaved: rounds of rac | assembled | lean on the same inputs.
  std::size_t i = 0;
  double fb = 0.0;
  auto f_rac = [&] {
    if ((i & kMask) == 0) ctrl.reset();
    ArmMeasurement<7> m = in.m[i & kMask];
    m.qd[0] += 0.0 * fb;
    const auto& o = ctrl.step(m, in.r[i & kMask]);
    fb = o.tau[0];
    do_not_optimize(o);
    ++i;
  };
  auto peer = [&](PinocchioPandaStep& st) {
    return [&] {
      if ((i & kMask) == 0) st.reset();
      ArmMeasurement<7> m = in.m[i & kMask];
      m.qd[0] += 0.0 * fb;
      const auto& tau = st.step(m, in.r[i & kMask]);
      fb = tau[0];
      do_not_optimize(tau);
      ++i;
    };
  };
  auto f_pin = peer(ps);
  auto f_lean = peer(lean);
  const auto v = h.run_interleaved(
      {{"panda_payload/rac", "TaskController::step"},
       {"panda_payload/pinocchio", "step from Pinocchio calls"},
       {"panda_payload/pinocchio", "lean step from Pinocchio calls"}},
      rounds, calls, warmup,
      {"TaskController<ChainModel<7>, Position3> from rac::panda_payload_scenario()",
       "computeJointJacobiansTimeVariation + frame J, dJ (LWA) + crba + computeCoriolisMatrix + "
       "computeGeneralizedGravity + computeJointTorqueRegressor(q, qd, qdd_p) (7 x 70, 10 columns used) + the same "
       "linear algebra",
       "computeJointJacobiansTimeVariation + frame J, dJ (LWA) + rnea(q, (qd + qd_p) / 2, qdd_p) - rnea_{g=0}(q, "
       "(qd - qd_p) / 2, 0) + jointBodyRegressor of both passes (tip body, J_7^T Y_b) + the same linear algebra: "
       "M qdd_p + C(q, qd) qd_p + g and the Slotine-Li W exactly, no M, C or 7 x 70 regressor"},
      f_rac, f_pin, f_lean);
  rs.insert(rs.end(), v.begin(), v.end());
}
#endif  // RAC_BENCH_WITH_PINOCCHIO

#endif  // !RAC_BENCH_TWO_LINK_ONLY

}  // namespace

int main(int argc, char** argv) {
  const rac_bench::Options opt = rac_bench::parse_options(argc, argv);
  if (opt.exit_code >= 0) return opt.exit_code;
  std::printf("rac task-step benchmark (%s): %s\n  flags: %s\n", RAC_BENCH_VARIANT,
              rac_bench::cpuinfo("model name").c_str(), RAC_BENCH_FLAGS);
  Harness h;
  std::vector<Result> rs;
  std::string notes;
#if !defined(RAC_BENCH_TWO_LINK_ONLY)
  {
    const rac::PandaPayloadScenario sc = rac::panda_payload_scenario();
    const ChainInputs<7> in = chain_inputs(sc, notes);
#if defined(RAC_BENCH_WITH_PINOCCHIO)
    // rac's step and the two Pinocchio steps, interleaved (Harness::run_interleaved).
    bench_panda_pinocchio(sc, in, h, rs, opt.calls, opt.warmup, opt.rounds, notes);
#else
    bench_chain_step("panda_payload/rac", sc, in, h, rs, opt.calls, opt.warmup,
                     "TaskController<ChainModel<7>, Position3> from rac::panda_payload_scenario()");
#endif
    bench_panda_pieces(sc, in, h, rs, opt.calls, opt.warmup);
    bench_panda_identifier(sc, h, rs, opt.calls, opt.warmup);
    bench_panda_loop(sc, in, h, rs, opt.calls, opt.warmup, opt.loops);
  }
  {
    const rac::Ur5PoseScenario sc = rac::ur5_pose_scenario();
    const ChainInputs<6> in = chain_inputs(sc, notes);
    bench_chain_step("ur5_pose/rac", sc, in, h, rs, opt.calls, opt.warmup,
                     "TaskController<ChainModel<6>, Pose6> from rac::ur5_pose_scenario()");
  }
#endif
  bench_two_link(h, rs, opt.calls, opt.warmup);

  if (!opt.out.empty()) {
    const std::string variant = std::string(RAC_BENCH_VARIANT) + (notes.empty() ? "" : "; " + notes);
    if (!rac_bench::write_json(opt.out, RAC_BENCH_FLAGS, variant, h, rs, opt.command)) {
      std::fprintf(stderr, "cannot write %s\n", opt.out.c_str());
      return 1;
    }
    std::printf("wrote %s\n", opt.out.c_str());
  }
  long bad = 0;
  for (const Result& r : rs)
    if (r.allocations != 0) ++bad;
  if (bad) std::printf("WARNING: %ld benchmarks allocated\n", bad);
  return 0;
}

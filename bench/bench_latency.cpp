// bench/bench_latency.cpp: per-call latency of the real-time path of rac.
//
//   rac_bench_latency [--out FILE.json] [--calls N] [--quick]
//
// Controller::step for every option that changes the work, Plant::step (RK4), the
// model terms, and 10 s closed loops (Simulation::run). See bench/README.md.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "harness.hpp"
#include "json_out.hpp"
#include "rac/rac.hpp"

#ifndef RAC_BENCH_FLAGS
#define RAC_BENCH_FLAGS "unknown"
#endif
#ifndef RAC_BENCH_VARIANT
#define RAC_BENCH_VARIANT "default"
#endif

using namespace rac;
using rac_bench::do_not_optimize;
using rac_bench::Harness;
using rac_bench::Result;

namespace {

constexpr std::size_t kInputs = 1024;  // power of two (mask)

struct Inputs {
  std::vector<Measurement> m;
  std::vector<Reference> r;
  std::vector<Vec2> tau;
  std::vector<PlantState> x;
};

// Inputs sampled along a real 10 s closed loop of a scenario (the paper's by default).
Inputs make_inputs(const Scenario& sc = paper_scenario()) {
  const SimulationLog L = simulate(sc);
  Inputs in;
  const std::size_t stride = (L.n - 1) / kInputs;
  for (std::size_t i = 0; i < kInputs; ++i) {
    const std::size_t k = i * stride;
    Measurement m;
    m.q = Vec2(L.q[2 * k], L.q[2 * k + 1]);
    m.qd = Vec2(L.qd[2 * k], L.qd[2 * k + 1]);
    m.X = Vec2(L.X[2 * k], L.X[2 * k + 1]);
    in.m.push_back(m);
    in.r.push_back(sc.path(L.t[k]));
    in.tau.emplace_back(L.tau[2 * k], L.tau[2 * k + 1]);
    PlantState x;
    x.q = m.q;
    x.qd = m.qd;
    in.x.push_back(x);
  }
  return in;
}

struct ControllerCase {
  const char* name;
  ControllerConfig cfg;
  const char* note;
};

std::vector<ControllerCase> controller_cases() {
  const ControllerConfig paper = paper_scenario().controller;
  std::vector<ControllerCase> v;
  auto add = [&](const char* name, const char* note, auto edit) {
    ControllerCase c{name, paper, note};
    edit(c.cfg);
    v.push_back(c);
  };
  add("paper", "proposed law, Slotine-Li regressor, discontinuous u_r, constant rho, V diagnostic on",
      [](ControllerConfig&) {});
  add("paper, no V diagnostic", "has_true_parameters = false: what a real-time user runs",
      [](ControllerConfig& c) { c.has_true_parameters = false; });
  add("acceleration regressor", "printed eq. (26): second regressor Y(q, qd, qdd_hat) for u_a and P_hat",
      [](ControllerConfig& c) { c.regressor = RegressorForm::acceleration; });
  add("boundary layer", "u_r = rho Z / max(|Z|, eps)", [](ControllerConfig& c) { c.robust_mode = RobustMode::boundary_layer; });
  add("rho bound", "eq. (33): rho = xi_f0 + xi_f1 |qd| + xi_t", [](ControllerConfig& c) {
    c.rho_mode = RhoMode::bound;
    c.xi_f0 = 8.5;
    c.xi_f1 = 2.0;
  });
  add("projection", "box projection of P_hat", [](ControllerConfig& c) {
    c.projection = true;
    c.P_min = Vec5::Constant(-50.0);
    c.P_max = Vec5::Constant(50.0);
  });
  add("saturation", "torque limit 35 N m", [](ControllerConfig& c) {
    c.torque_limit = true;
    c.tau_max = Vec2(35.0, 35.0);
  });
  add("full Gamma", "non-diagonal Gamma: 5x5 product in the update", [](ControllerConfig& c) {
    c.Gamma(0, 1) = c.Gamma(1, 0) = 0.3;
  });
  add("tuned", "tuned scenario's controller on the paper's inputs: saturated on every one, so its estimator is "
      "frozen (the adapting step: the interleaved row below)",
      [](ControllerConfig& c) { c = tuned_scenario().controller; });
  add("law computed_torque", "baseline: no adaptation, no robust term",
      [](ControllerConfig& c) { c.law = Law::computed_torque; });
  add("law adaptive", "baseline: Slotine-Li adaptive, no robust term", [](ControllerConfig& c) { c.law = Law::adaptive; });
  add("law robust", "baseline: sliding mode, no adaptation", [](ControllerConfig& c) { c.law = Law::robust; });
  add("law pd_gravity", "baseline: task-space PD + gravity", [](ControllerConfig& c) { c.law = Law::pd_gravity; });
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  const rac_bench::Options opt = rac_bench::parse_options(argc, argv);
  if (opt.exit_code >= 0) return opt.exit_code;
  const long calls = opt.calls, loops = opt.loops, warmup = opt.warmup;
  const std::string& out = opt.out;
  const std::string& command = opt.command;

  std::printf("rac C++ latency benchmark (%s): %s\n  flags: %s\n", RAC_BENCH_VARIANT,
              rac_bench::cpuinfo("model name").c_str(), RAC_BENCH_FLAGS);
  Harness h;
  std::printf("  timer: %s, %.4f ns/tick, cost median %.1f ns (p99 %.1f)\n", rac_bench::timer_name(), h.ns_per_tick(),
              h.timer_cost_ns().median, h.timer_cost_ns().p99);

  const Inputs in = make_inputs();
  const std::size_t mask = kInputs - 1;
  std::vector<Result> rs;

  // ---- Controller::step ---------------------------------------------------------------
  for (const ControllerCase& c : controller_cases()) {
    Controller ctrl(c.cfg);
    std::size_t i = 0;
    double fb = 0.0;
    auto f = [&] {
      if ((i & mask) == 0) ctrl.reset();  // keep P_hat on the trajectory it was sampled from
      Measurement m = in.m[i & mask];
      m.qd[0] += 0.0 * fb;  // data dependency on the previous output
      const ControlOutput& o = ctrl.step(m, in.r[i & mask]);
      fb = o.tau[0] + o.tau[1];
      do_not_optimize(o);
      ++i;
    };
    rs.push_back(h.run("controller_step", c.name, f, calls, warmup, c.note));
  }

  // ---- tuned adapting, interleaved with paper (issue 24) -------------------------------------
  // On the paper's inputs (the rows above) `tuned` saturates its torque on every sample
  // and freezes its estimator (freeze_adaptation_when_saturated): that row times the law
  // without its update. Here `tuned` runs on inputs sampled from its own closed loop
  // (saturated only in the first ~0.15 s, i.e. on ~2 % of them), so the composite update
  // runs on nearly every call; paper on its own, in A B A B ... rounds for the ratio.
  {
    const Inputs tin = make_inputs(tuned_scenario());
    Controller cp(paper_scenario().controller), ct(tuned_scenario().controller);
    std::size_t ip = 0, it = 0;
    double fbp = 0.0, fbt = 0.0;
    long saturated = 0;
    auto fp = [&] {
      if ((ip & mask) == 0) cp.reset();
      Measurement m = in.m[ip & mask];
      m.qd[0] += 0.0 * fbp;
      const ControlOutput& o = cp.step(m, in.r[ip & mask]);
      fbp = o.tau[0] + o.tau[1];
      do_not_optimize(o);
      ++ip;
    };
    auto ft = [&] {
      if ((it & mask) == 0) ct.reset();
      Measurement m = tin.m[it & mask];
      m.qd[0] += 0.0 * fbt;
      const ControlOutput& o = ct.step(m, tin.r[it & mask]);
      fbt = o.tau[0] + o.tau[1];
      saturated += o.saturated;
      do_not_optimize(o);
      ++it;
    };
    const std::vector<Result> pair = h.run_interleaved(
        {{"controller_step", "paper (interleaved with tuned, adapting)"},
         {"controller_step", "tuned, adapting (inputs of its own loop, interleaved)"}},
        opt.rounds, calls, warmup,
        {"paper, V diagnostic on, its own inputs", "tuned scenario's controller on inputs of its own 10 s loop: composite "
                                                    "update with bounded forgetting and joint terms on ~98 % of calls"},
        fp, ft);
    rs.insert(rs.end(), pair.begin(), pair.end());
    std::printf("  tuned, adapting: torque saturated (estimator frozen) on %.1f %% of %zu calls\n",
                100.0 * static_cast<double>(saturated) / static_cast<double>(it), it);
  }

  // ---- Plant::step (RK4, Table 1 friction and disturbance) --------------------------------
  {
    const Scenario sc = paper_scenario();
    for (int sub : {1, 4}) {
      Plant plant(sc.arm, sc.terms, sub);
      std::size_t i = 0;
      auto f = [&] {
        if ((i & 63) == 0) plant.set_state(in.x[i & mask]);  // stay on the sampled trajectory
        plant.step(in.tau[i & mask], 1e-3);
        do_not_optimize(plant.state());
        ++i;
      };
      rs.push_back(h.run("plant_step", sub == 1 ? "rk4 1 substep" : "rk4 4 substeps", f, calls, warmup,
                         "Plant::step(tau, 1 ms): 4 (x substeps) forward-dynamics evaluations, each with its own sin/cos"));
    }
  }

  // ---- model terms (from q: sin/cos included) ------------------------------------------------
  {
    const Vec5 th = theta(table1_arm());
    std::size_t i = 0;
    double fb = 0.0;
    auto next_q = [&] {
      Vec2 q = in.m[i & mask].q;
      q[0] += 0.0 * fb;
      return q;
    };
    auto bench = [&](const char* name, auto&& body) {
      i = 0;
      auto f = [&] {
        body();
        ++i;
      };
      rs.push_back(h.run("model", name, f, calls, warmup, "from q: the sin/cos pair per angle included"));
    };
    bench("trig (2 sin/cos)", [&] {
      const Trig t = trig(next_q());
      fb = t.c12;
      do_not_optimize(t);
    });
    bench("mass_matrix", [&] {
      const Mat2 M = mass_matrix(th, trig(next_q()));
      fb = M(0, 0);
      do_not_optimize(M);
    });
    bench("coriolis_matrix", [&] {
      const Mat2 C = coriolis_matrix(th, trig(next_q()), in.m[i & mask].qd);
      fb = C(0, 0);
      do_not_optimize(C);
    });
    bench("gravity", [&] {
      const Vec2 G = gravity(th, trig(next_q()));
      fb = G[0];
      do_not_optimize(G);
    });
    bench("M, C, G together", [&] {
      const Trig t = trig(next_q());
      const Mat2 M = mass_matrix(th, t);
      const Mat2 C = coriolis_matrix(th, t, in.m[i & mask].qd);
      const Vec2 G = gravity(th, t);
      fb = M(0, 0) + C(0, 0) + G[0];
      do_not_optimize(M);
      do_not_optimize(C);
      do_not_optimize(G);
    });
    bench("regressor_slotine_li", [&] {
      const Measurement& m = in.m[i & mask];
      const Mat25 Y = regressor_slotine_li(trig(next_q()), m.qd, m.qd, m.qd);
      fb = Y(0, 1);
      do_not_optimize(Y);
    });
    bench("regressor (Table 3)", [&] {
      const Measurement& m = in.m[i & mask];
      const Mat25 Y = regressor(trig(next_q()), m.qd, m.qd);
      fb = Y(0, 1);
      do_not_optimize(Y);
    });
    bench("forward_kinematics", [&] {
      const Vec2 X = forward_kinematics(1.0, 1.0, next_q());
      fb = X[0];
      do_not_optimize(X);
    });
    bench("jacobian", [&] {
      const Mat2 J = jacobian(1.0, 1.0, next_q());
      fb = J(0, 0);
      do_not_optimize(J);
    });
  }

  // ---- closed loops ------------------------------------------------------------------------
  for (const char* name : {"paper", "tuned"}) {
    const Scenario sc = std::string(name) == "paper" ? paper_scenario() : tuned_scenario();
    Simulation sim(sc);  // allocates the log; run() must not
    auto f = [&] { do_not_optimize(sim.run()); };
    rs.push_back(h.run_long("closed_loop_10s", std::string("Simulation::run ") + name, f, loops, 3,
                            "10 s at 1 kHz: 10001 controller steps, 10000 RK4 plant steps, every sample logged"));
  }
  {
    Scenario sc = tuned_scenario();
    sc.log_every = 100;
    Simulation sim(sc);
    auto f = [&] { do_not_optimize(sim.run()); };
    rs.push_back(h.run_long("closed_loop_10s", "Simulation::run tuned, log_every=100", f, loops, 3,
                            "10 s at 1 kHz, every 100th sample logged"));
  }
  {
    const Scenario sc = tuned_scenario();
    auto f = [&] {
      SimulationLog L = simulate(sc);
      do_not_optimize(L);
    };
    rs.push_back(h.run_long("closed_loop_10s", "rac::simulate tuned (allocating)", f, loops, 3,
                            "construct + run + trim: allocates the log (not the real-time path)"));
  }

  if (!out.empty()) {
    if (!rac_bench::write_json(out, RAC_BENCH_FLAGS, RAC_BENCH_VARIANT, h, rs, command)) {
      std::fprintf(stderr, "cannot write %s\n", out.c_str());
      return 1;
    }
    std::printf("wrote %s\n", out.c_str());
  }
  long bad = 0;
  for (const Result& r : rs)
    if (r.allocations != 0 && r.name.find("allocating") == std::string::npos) ++bad;
  if (bad) std::printf("WARNING: %ld real-time benchmarks allocated\n", bad);
  return 0;
}

// tests/cpp/test_faults.cpp: the fault response (rac/fault_policy.hpp) and the bounds a
// configuration may ask for (issue 13).
//  - each policy's safe torque equals its formula, bit for bit, and the status names it;
//  - hold keeps the last good torque for exactly ceil(hold_time / dt) samples, then gravity;
//  - check first, then clip: a non-finite torque is FAULT_NUMERICAL even with the limit on;
//  - derived quantities: a nominal arm of 1e200 is refused at construction;
//  - set_P_hat validates like the constructor and keeps the estimate on refusal;
//  - Scenario::validate refuses dt = 1e-300 and a log above max_log_bytes, naming the bytes;
//  - run_batch: an exception in a worker becomes a BatchError naming the run, the others stop;
//  - Simulation::run(stop) ends early with the rows written so far;
//  - the sensor dropout gives NaN measurements exactly on [start, start + duration).
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "check.hpp"
#include "rac/rac.hpp"
#include "rac/study.hpp"

using namespace rac;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool same_bits(const Vec2& a, const Vec2& b) { return std::memcmp(a.data(), b.data(), sizeof(double) * 2) == 0; }

struct Input {
  Measurement m;
  Reference r;
};

// A valid input near the circle of the paper at sample k.
Input input_at(int k) {
  const Path p = Path::circle(Vec2(1.0, 1.0), 0.2, 1.0);
  Input in;
  in.r = p(1e-3 * k);
  in.m.q = Vec2(0.2 + 1e-3 * k, 1.4 - 5e-4 * k);
  in.m.qd = Vec2(0.3, -0.2);
  in.m.X = forward_kinematics(1.0, 1.0, in.m.q);
  return in;
}

template <typename F>
bool throws_with(F&& f, const char* needle) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    if (std::string(e.what()).find(needle) != std::string::npos) return true;
    std::fprintf(stderr, "  message without '%s': %s\n", needle, e.what());
    return false;
  }
  return false;
}

void test_policies() {
  ControllerConfig base = tuned_scenario().controller;
  const Vec5 thk = theta(base.known);
  for (FaultPolicy pol : {FaultPolicy::nominal_gravity, FaultPolicy::gravity, FaultPolicy::hold}) {
    ControllerConfig cfg = base;
    cfg.fault_policy = pol;
    cfg.fault_damping = Vec2(3.0, 1.5);
    cfg.fault_hold_time = 0.0105;  // 11 samples at 1 ms: 0, 1, ..., 10 ms < 10.5 ms
    Controller c(cfg);
    Vec2 last_tau;
    for (int k = 0; k < 50; ++k) {
      const Input in = input_at(k);
      last_tau = c.step(in.m, in.r).tau;
    }
    const Vec5 P = c.P_hat();
    // X drops out: q, qd still usable.
    for (int k = 50; k < 70; ++k) {
      Input in = input_at(k);
      in.m.X[0] = kNaN;
      const ControlOutput& o = c.step(in.m, in.r);
      CHECK(status::is_fault(o.status) && (o.status & status::kFaultNonFinite));
      CHECK(c.P_hat() == P);
      const Trig tr = trig(in.m.q);
      Vec2 want;
      std::uint32_t bits = 0;
      if (pol == FaultPolicy::hold && k - 50 < 11) {
        want = last_tau;
        bits = status::kSafeHold;
      } else if (pol == FaultPolicy::nominal_gravity) {
        want = gravity(thk, tr);
      } else {
        want = gravity(Vec5(thk + P), tr) + c.joint_terms().head<2>() - cfg.fault_damping.cwiseProduct(in.m.qd);
        bits = status::kSafeGravity | status::kSafeDamped;
      }
      want = want.cwiseMax(-cfg.tau_max).cwiseMin(cfg.tau_max);
      CHECK_MSG(same_bits(o.tau, want), "policy %g sample %g: tau_1 %g", double(pol), double(k), o.tau[0]);
      CHECK_MSG((o.status & (status::kSafeHold | status::kSafeGravity | status::kSafeDamped | status::kSafeZero)) == bits,
                "policy %g sample %g status %g", double(pol), double(k), double(o.status));
    }
    // Recovery: the next valid step runs the law again and a new fault run holds again.
    const Input ok = input_at(70);
    CHECK(!status::is_fault(c.step(ok.m, ok.r).status));
    // Every measurement lost: gravity at the last valid q, no damping.
    Input all = input_at(71);
    all.m.q = Vec2(kNaN, kNaN);
    all.m.qd = Vec2(kNaN, kNaN);
    const ControlOutput& o = c.step(all.m, all.r);
    if (pol == FaultPolicy::gravity) {
      const Vec2 g = gravity(Vec5(thk + c.P_hat()), trig(ok.m.q)) + c.joint_terms().head<2>();
      CHECK(same_bits(o.tau, Vec2(g.cwiseMax(-cfg.tau_max).cwiseMin(cfg.tau_max))));
      CHECK((o.status & status::kSafeGravity) && !(o.status & status::kSafeDamped));
    }
    if (pol == FaultPolicy::hold) CHECK(o.status & status::kSafeHold);
  }
  // No valid sample yet: zero torque, kSafeZero.
  Controller fresh(base);
  Input in = input_at(0);
  in.m.q[1] = kNaN;
  const ControlOutput& o = fresh.step(in.m, in.r);
  CHECK(o.tau == Vec2::Zero() && (o.status & status::kSafeZero));
}

void test_check_then_clip() {
  // A finite, huge nominal model whose torque overflows for an in-range input: the
  // limit must not turn Inf into tau_max with SATURATED only.
  ControllerConfig cfg;
  cfg.known = ArmParameters{1e101, 1e101, 1e101, 1e101, 9.8};  // theta_k ~ 1e303: finite
  cfg.torque_limit = true;
  cfg.tau_max = Vec2(35.0, 35.0);
  Controller c(cfg);
  Input in = input_at(0);
  in.r.Xd_ddot = Vec2(9e5, -9e5);  // before issue 13: clipped to tau_max, status SATURATED only
  const ControlOutput& o = c.step(in.m, in.r);
  CHECK(o.status & status::kFaultNumerical);
  CHECK(all_finite(o.tau) && o.tau.cwiseAbs().maxCoeff() <= 35.0);
}

void test_derived_and_setters() {
  ControllerConfig cfg;
  cfg.known = ArmParameters{1e200, 1e200, 1e200, 1e200, 9.8};
  CHECK(throws_with([&] { Controller c(cfg); }, "theta_k"));
  ControllerConfig g;
  g.Gamma = Mat5::Identity() * 1e-320;  // positive definite, Gamma^-1 = Inf
  CHECK(throws_with([&] { Controller c(g); }, "Gamma"));
  ControllerConfig f;
  f.fault_hold_time = -1.0;
  CHECK(throws_with([&] { Controller c(f); }, "fault_hold_time"));
  f = ControllerConfig{};
  f.fault_damping = Vec2(kNaN, 1.0);
  CHECK(throws_with([&] { Controller c(f); }, "fault_damping"));

  ControllerConfig p = tuned_scenario().controller;  // projection on, [0, P_max]
  Controller c(p);
  const Vec5 before = c.P_hat();
  CHECK(throws_with([&] { c.set_P_hat(Vec5::Constant(kNaN)); }, "finite"));
  CHECK(throws_with([&] { c.set_P_hat(Vec5::Constant(-1.0)); }, "P_min, P_max"));
  CHECK(c.P_hat() == before);
  c.set_P_hat(Vec5::Constant(0.5));
  CHECK(c.P_hat() == Vec5::Constant(0.5));
}

void test_scenario_bounds() {
  Scenario sc = tuned_scenario();
  sc.controller.dt = 1e-300;
  CHECK(throws_with([&] { sc.validate(); }, "controller.dt"));
  sc = tuned_scenario();
  sc.duration = 1e6;  // 1e9 rows x 156 B
  CHECK(throws_with([&] { sc.validate(); }, "bytes"));
  sc.log_every = 1000;  // 1e6 rows: fine
  sc.validate();
  CHECK(sc.log_rows() == 1000001u);
  sc = tuned_scenario();
  sc.max_log_bytes = 1000.0;  // 10001 rows do not fit
  CHECK(throws_with([&] { sc.validate(); }, "max_log_bytes"));
  sc = tuned_scenario();
  sc.sensor.dropout_duration = -1.0;
  CHECK(throws_with([&] { sc.validate(); }, "dropout_duration"));
}

void test_batch_errors() {
  std::atomic<bool> stop{false};
  std::atomic<std::size_t> done{0}, ran{0};
  bool caught = false;
  try {
    run_batch(
        200, 2, stop,
        [&](std::size_t i) {
          ran.fetch_add(1);
          if (i == 7) throw std::invalid_argument("boom");
          // each job takes a while, as real runs do: without it the other worker can
          // finish all 200 empty jobs before the failing one reaches its throw (seen
          // under load), and the check below would test the scheduler, not the stop
          std::this_thread::sleep_for(std::chrono::milliseconds(1));
        },
        &done);
  } catch (const BatchError& e) {
    caught = true;
    CHECK(e.index() == 7);
    CHECK(std::string(e.what()).find("run 7 of 200: boom") != std::string::npos);
    bool inner = false;
    try {
      std::rethrow_exception(e.cause());
    } catch (const std::invalid_argument&) {
      inner = true;
    }
    CHECK(inner);
  }
  CHECK(caught);
  CHECK(stop.load());
  CHECK_MSG(ran.load() < 200, "jobs run after the failure: %g of %g", double(ran.load()), 200.0);
  // An invalid scenario inside run_metrics_batch is a BatchError too, not std::terminate.
  std::vector<Scenario> scs(3, tuned_scenario());
  for (auto& s : scs) s.duration = 0.05;
  scs[2].controller.dt = 1e-300;
  std::vector<RunMetrics> out;
  caught = false;
  try {
    run_metrics_batch(scs, MetricsOptions{}, 2, out);
  } catch (const BatchError& e) {
    caught = e.index() == 2;
  }
  CHECK(caught);
}

void test_stop_and_dropout() {
  Scenario sc = tuned_scenario();
  sc.duration = 5.0;
  Simulation sim(sc);
  int calls = 0;
  const SimulationLog& L = sim.run([&]() noexcept { return ++calls == 3; });
  CHECK(L.interrupted);
  // stop() is asked after periods 1023, 2047, 3071: rows 0..3070 are written.
  CHECK_MSG(L.n == 3 * Simulation::kPollPeriods - 1, "rows %g", double(L.n), 0.0);
  const SimulationLog& F = sim.run();
  CHECK(!F.interrupted && F.n == 5001u);

  sc.duration = 2.0;
  sc.sensor.dropout_start = 0.5;
  sc.sensor.dropout_duration = 0.1;
  Simulation d(sc);
  const SimulationLog& D = d.run();
  std::size_t faulted = 0, first = 0;
  for (std::size_t i = 0; i < D.n; ++i)
    if (status::is_fault(D.status[i])) {
      if (!faulted) first = i;
      ++faulted;
    }
  CHECK_MSG(faulted == 100 && first == 500, "faulted %g from %g", double(faulted), double(first));
}

}  // namespace

int main() {
  test_policies();
  test_check_then_clip();
  test_derived_and_setters();
  test_scenario_bounds();
  test_batch_errors();
  test_stop_and_dropout();
  return rac_test::finish("test_faults");
}

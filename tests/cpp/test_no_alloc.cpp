// tests/cpp/test_no_alloc.cpp: the real-time path allocates nothing (STYLE: Drake's
// limit_malloc). alloc_count.hpp interposes the allocator in this executable and
// counts calls while a window is open. Eigen and operator new both end in malloc.
// A positive control proves the counter sees a std::vector allocation.
//
// Under AddressSanitizer (RAC_SANITIZE=address) the test skips itself (exit 77, CTest
// "skipped"): ASan replaces malloc with its own, so the interposition below can
// neither link nor count; the allocation contract is checked by the normal build.
#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define RAC_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define RAC_ASAN 1
#endif
#ifdef RAC_ASAN
#include <cstdio>
int main() {
  std::printf("test_no_alloc: SKIPPED under AddressSanitizer (it interposes malloc, which ASan owns)\n");
  return 77;
}
#else
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <limits>
#include <vector>

#include "check.hpp"
#include "rac/rac.hpp"

#if !defined(__GLIBC__)
#error "test_no_alloc interposes glibc's allocator (__libc_malloc); build it on glibc"
#endif

#include "alloc_count.hpp"

using namespace rac;

namespace {

// RAII window: counts allocator calls between construction and calls().
class AllocCounter {
 public:
  AllocCounter() { rac_alloc_count::start(); }
  ~AllocCounter() { rac_alloc_count::stop(); }
  long stop() { return rac_alloc_count::stop(); }
};

// Sink that the optimiser cannot see through (keeps the positive control's allocation).
void* volatile g_sink = nullptr;

void test_positive_control() {
  volatile std::size_t n = 100;
  long calls;
  {
    AllocCounter c;
    std::vector<double>* v = new std::vector<double>(n, 1.0);
    g_sink = v->data();
    delete v;
    calls = c.stop();
  }
  std::printf("  positive control: std::vector allocation counted %ld calls\n", calls);
  CHECK_LE(2, calls);  // at least: new vector object, its buffer (plus their frees)
  {
    AllocCounter c;
    g_sink = std::malloc(n);
    std::free(g_sink);
    calls = c.stop();
  }
  CHECK_EQ_INT(calls, 2);
  {
    AllocCounter c;
    calls = c.stop();
  }
  CHECK_EQ_INT(calls, 0);
}

struct Variant {
  const char* name;
  ControllerConfig cfg;
  bool measure_x_dot = false;
  bool near_singular = false;   // feed q2 oscillating around 0 (damped inverse)
  bool faults = false;          // NaN/Inf/huge inputs on some samples
  std::uint32_t expect_bits = 0;  // status bits that must have been seen (the option acted)
};

std::vector<Variant> variants() {
  std::vector<Variant> v;
  const Scenario sc = paper_scenario();
  auto add = [&](const char* name, auto edit, std::uint32_t bits = 0) {
    Variant x;
    x.name = name;
    x.cfg = sc.controller;
    edit(x);
    x.expect_bits |= bits;
    v.push_back(x);
  };
  add("proposed (paper)", [](Variant&) {});
  add("computed_torque", [](Variant& x) { x.cfg.law = Law::computed_torque; });
  add("adaptive", [](Variant& x) { x.cfg.law = Law::adaptive; });
  add("robust", [](Variant& x) { x.cfg.law = Law::robust; });
  add("pd_gravity", [](Variant& x) { x.cfg.law = Law::pd_gravity; });
  add("acceleration regressor", [](Variant& x) { x.cfg.regressor = RegressorForm::acceleration; });
  add("acceleration regressor + qdd filter", [](Variant& x) {
    x.cfg.regressor = RegressorForm::acceleration;
    x.cfg.qdd_filter_time_constant = 0.01;
  });
  add("rho bound", [](Variant& x) {
    x.cfg.rho_mode = RhoMode::bound;
    x.cfg.xi_f0 = 8.5;
    x.cfg.xi_f1 = 2.0;
  });
  add("boundary layer", [](Variant& x) { x.cfg.robust_mode = RobustMode::boundary_layer; });
  add("projection", [](Variant& x) {
        x.cfg.projection = true;
        x.cfg.P_min = Vec5::Constant(-1e-4);  // tight: the projection acts within 0.5 s
        x.cfg.P_max = Vec5::Constant(1e-4);
      },
      status::kProjected);
  add("torque limit", [](Variant& x) {
        x.cfg.torque_limit = true;
        x.cfg.tau_max = Vec2(20.0, 20.0);
      },
      status::kSaturated);
  add("torque limit + freeze adaptation", [](Variant& x) {
        x.cfg.torque_limit = true;
        x.cfg.tau_max = Vec2(20.0, 20.0);
        x.cfg.freeze_adaptation_when_saturated = true;
      },
      status::kSaturated);
  add("full Gamma", [](Variant& x) {
    x.cfg.Gamma = Mat5::Identity() * 2.0;
    x.cfg.Gamma(0, 1) = x.cfg.Gamma(1, 0) = 0.5;
    x.cfg.Gamma(3, 4) = x.cfg.Gamma(4, 3) = -0.3;
  });
  add("has_true_parameters off", [](Variant& x) { x.cfg.has_true_parameters = false; });
  add("nominal Jacobian lengths", [](Variant& x) { x.cfg.jacobian_lengths = Vec2(0.9, 0.9); });
  add("measured X_dot", [](Variant& x) { x.measure_x_dot = true; });
  add("near-singular q2 (damped inverse)", [](Variant& x) { x.near_singular = true; }, status::kSingular);
  add("fault inputs", [](Variant& x) { x.faults = true; },
      status::kFaultNonFinite | status::kFaultRange);
  add("tuned scenario", [](Variant& x) { x.cfg = tuned_scenario().controller; });
  return v;
}

// 100,000 Controller::step + Plant::step pairs after a warm-up; the plant and the
// controller are reset every 500 periods (inside the window: reset() is on the RT path
// too) so that even the unstable printed form is exercised on finite states.
void run_variant(const Variant& v) {
  const Scenario sc = paper_scenario();
  Controller ctrl(v.cfg);
  Plant plant(sc.arm, sc.terms, 1);
  const double dt = v.cfg.dt;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::uint32_t seen = 0;
  long nominal = 0;
  auto period = [&](long k) {
    if (k % 500 == 0) {
      plant.set_state(sc.initial);
      plant.set_time(0.0);
      ctrl.reset();
    }
    Measurement m;
    m.q = plant.state().q;
    m.qd = plant.state().qd;
    m.X = plant.X();
    if (v.measure_x_dot) {
      m.has_X_dot = true;
      m.X_dot = plant.X_dot();
    }
    if (v.near_singular) {
      m.q[1] = 1e-3 * std::sin(0.01 * static_cast<double>(k));
      m.X = forward_kinematics(1.0, 1.0, m.q);
    }
    Reference r = sc.path(plant.time());
    if (v.faults) {
      switch (k % 7) {
        case 1: m.q[0] = nan; break;
        case 3: r.Xd_ddot[1] = std::numeric_limits<double>::infinity(); break;
        case 5: m.X[0] = 1e300; break;
        default: break;
      }
    }
    const ControlOutput& o = ctrl.step(m, r);
    seen |= o.status;
    if (!status::is_fault(o.status)) ++nominal;
    plant.step(o.tau, dt);
  };
  for (long k = 0; k < 1000; ++k) period(k);  // warm-up (first-touch of everything)
  seen = 0;
  nominal = 0;
  long calls;
  {
    AllocCounter c;
    for (long k = 0; k < 100000; ++k) period(k);
    calls = c.stop();
  }
  std::printf("  %-38s allocations: %ld  (status seen 0x%02x, nominal steps %ld)\n", v.name, calls,
              static_cast<unsigned>(seen), nominal);
  CHECK_EQ_INT(calls, 0);
  // The option really acted (the test cannot pass by skipping the code path).
  CHECK_MSG((seen & v.expect_bits) == v.expect_bits, "status seen %g, expected bits %g", static_cast<double>(seen),
            static_cast<double>(v.expect_bits));
  CHECK_LT(50000, nominal);
  CHECK(all_finite(plant.state().q) && all_finite(plant.state().qd));
}

// Simulation::run() after construction: the log and the delay line are sized by the
// constructor, run() only writes into them.
void test_simulation_run() {
  Scenario plain = paper_scenario();
  Scenario busy = paper_scenario();
  busy.sensor.delay_samples = 3;
  busy.sensor.x_noise_std = 1e-4;
  busy.sensor.encoder_resolution = 1e-5;
  busy.sensor.measure_x_dot = true;
  busy.payload.enabled = true;
  busy.substeps = 4;
  busy.log_every = 10;
  busy.duration = 3.0;
  Scenario literal = paper_literal_scenario();  // diverges: the early exit path
  for (const Scenario* sc : {&plain, &busy, &literal}) {
    Simulation s(*sc);
    long calls;
    {
      AllocCounter c;
      s.run();
      s.run();
      calls = c.stop();
    }
    std::printf("  Simulation::run() x2 (n = %zu rows): allocations %ld\n", s.log().n, calls);
    CHECK_EQ_INT(calls, 0);
    CHECK(s.log().n > 100);
  }
}

}  // namespace

int main() {
  test_positive_control();
  for (const Variant& v : variants()) run_variant(v);
  test_simulation_run();
  return rac_test::finish("test_no_alloc");
}
#endif  // RAC_ASAN

// examples/rt_loop.cpp: rac::Controller in a fixed-rate 1 kHz loop with absolute
// deadlines (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)), against the simulated
// Plant stepped once per period. Prints period jitter (actual period - 1 ms),
// overruns, the worst step compute time and the final tracking error.
//
//   rt_loop [periods=2000] [paper|tuned]
//
// The loop allocates nothing: every buffer is sized before the first deadline. For
// real-time scheduling run it as root (SCHED_FIFO and mlockall are attempted and their
// outcome is printed); without them the jitter is whatever the OS scheduler gives.
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "rac/rac.hpp"

namespace {

constexpr long kNsPerSec = 1000000000L;

long long to_ns(const timespec& t) { return static_cast<long long>(t.tv_sec) * kNsPerSec + t.tv_nsec; }
timespec from_ns(long long ns) {
  timespec t;
  t.tv_sec = static_cast<time_t>(ns / kNsPerSec);
  t.tv_nsec = static_cast<long>(ns % kNsPerSec);
  return t;
}
long long now_ns() {
  timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return to_ns(t);
}

// q-th quantile (0..1) of a sorted sample, nearest rank.
double quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0.0;
  const std::size_t i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(sorted.size()))) - 1;
  return sorted[std::min(i, sorted.size() - 1)];
}

}  // namespace

int main(int argc, char** argv) {
  long periods = 2000;
  const char* which = "paper";
  if (argc > 1) periods = std::strtol(argv[1], nullptr, 10);
  if (argc > 2) which = argv[2];
  if (periods < 2) {
    std::fprintf(stderr, "usage: %s [periods>=2, default 2000] [paper|tuned]\n", argv[0]);
    return 2;
  }
  const bool tuned = std::strcmp(which, "tuned") == 0;
  if (!tuned && std::strcmp(which, "paper") != 0) {
    std::fprintf(stderr, "unknown scenario '%s' (paper or tuned)\n", which);
    return 2;
  }

  // Configure (validates, may throw) before the loop; nothing below allocates.
  const rac::Scenario sc = tuned ? rac::tuned_scenario() : rac::paper_scenario();
  rac::Controller ctrl(sc.controller);
  rac::Plant plant(sc.arm, sc.terms, sc.substeps);
  plant.set_state(sc.initial);
  const double dt = sc.controller.dt;
  const long long period_ns = std::llround(dt * 1e9);
  std::vector<long long> wake(static_cast<std::size_t>(periods));
  std::vector<double> compute_us(static_cast<std::size_t>(periods));

  const bool locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
  sched_param sp{};
  sp.sched_priority = 80;
  const bool fifo = sched_setscheduler(0, SCHED_FIFO, &sp) == 0;

  long overruns = 0;
  std::uint32_t status_union = 0;
  rac::Vec2 e_final = rac::Vec2::Zero();
  long long deadline = now_ns() + period_ns;  // first release one period from now
  for (long k = 0; k < periods; ++k) {
    const timespec ts = from_ns(deadline);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
      // EINTR: sleep again to the same absolute deadline
    }
    const long long start = now_ns();
    wake[static_cast<std::size_t>(k)] = start;

    // Measure (perfect sensor), control, actuate: one period of the real-time callback.
    rac::Measurement m;
    m.q = plant.state().q;
    m.qd = plant.state().qd;
    m.X = plant.X();
    const rac::Reference r = sc.path(static_cast<double>(k) * dt);
    const rac::ControlOutput& out = ctrl.step(m, r);
    status_union |= out.status;
    e_final = out.e;
    plant.step(out.tau, dt);  // the simulated arm, integrated over the coming period

    const long long end = now_ns();
    compute_us[static_cast<std::size_t>(k)] = 1e-3 * static_cast<double>(end - start);
    deadline += period_ns;
    if (end > deadline) {
      ++overruns;
      // Skip the missed releases instead of bursting to catch up.
      while (deadline < end) deadline += period_ns;
    }
  }

  std::vector<double> jitter_us;
  jitter_us.reserve(static_cast<std::size_t>(periods - 1));
  for (long k = 1; k < periods; ++k)
    jitter_us.push_back(1e-3 * static_cast<double>(wake[k] - wake[k - 1] - period_ns));
  std::sort(jitter_us.begin(), jitter_us.end());
  const double max_compute = *std::max_element(compute_us.begin(), compute_us.end());

  std::printf("rt_loop: scenario %s, %ld periods of %.3f ms (%.3f s simulated)\n", which, periods, dt * 1e3,
              static_cast<double>(periods) * dt);
  std::printf("  scheduling: SCHED_FIFO %s, mlockall %s\n", fifo ? "on" : "unavailable (not root?)",
              locked ? "on" : "unavailable");
  std::printf("  period jitter [us] (actual period - %.0f us): min %.1f  median %.1f  p99 %.1f  max %.1f\n",
              static_cast<double>(period_ns) * 1e-3, jitter_us.front(), quantile(jitter_us, 0.5),
              quantile(jitter_us, 0.99), jitter_us.back());
  std::printf("  overruns: %ld   max step compute time: %.2f us\n", overruns, max_compute);
  std::printf("  final tracking error |e| = %.3f mm  (e = [%.3f, %.3f] mm), status bits seen 0x%02x\n",
              e_final.norm() * 1e3, e_final[0] * 1e3, e_final[1] * 1e3, static_cast<unsigned>(status_union));
  return rac::status::is_fault(status_union) ? 1 : 0;
}

// examples/panda_loop.cpp: the Panda at 1 kHz the way a robot would run it.
// TaskController<ChainModel<7>, Position3> configured as the panda_payload scenario
// (rac::panda_payload_scenario(): 3-D position task with a null-space posture term,
// nominal model = URDF x 0.8, the 2 kg payload adapted), released by absolute
// deadlines (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME), as rt_loop.cpp), against
// a simulated plant standing in for the robot (rac::ChainPlant on the true URDF, the
// scenario's joint friction, the payload attached unannounced at its time). Prints the
// step's median / p99 / max compute time, the period jitter, overruns, the status bits
// seen and the tracking error at the end.
//
//   panda_loop [--duration SECONDS]   (default 10; at least 2 periods)
//
// Exit status: 0 when no fault status was seen, 1 on a fault, 2 on bad arguments.
// Nothing is allocated inside the loop; SCHED_FIFO and mlockall are attempted and
// reported (without root the jitter is the OS scheduler's).
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "rac/chain/chain.hpp"
#include "rac/task/scenarios.hpp"

namespace {

constexpr long long kNsPerSec = 1000000000LL;

long long now_ns() {
  timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<long long>(t.tv_sec) * kNsPerSec + t.tv_nsec;
}
timespec from_ns(long long ns) {
  timespec t;
  t.tv_sec = static_cast<time_t>(ns / kNsPerSec);
  t.tv_nsec = static_cast<long>(ns % kNsPerSec);
  return t;
}
double quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0.0;
  const std::size_t i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(sorted.size()))) - 1;
  return sorted[std::min(i, sorted.size() - 1)];
}

int usage(const char* argv0) {
  std::fprintf(stderr, "usage: %s [--duration SECONDS]  (default 10 s at 1 kHz; >= 2 periods)\n", argv0);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  double duration = 10.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--duration" && i + 1 < argc) {
      char* end = nullptr;
      duration = std::strtod(argv[++i], &end);
      if (end == argv[i] || *end != '\0' || !std::isfinite(duration)) return usage(argv[0]);
    } else if (a == "--help" || a == "-h") {
      usage(argv[0]);
      return 0;
    } else {
      return usage(argv[0]);
    }
  }

  // Configure (validates, may throw, allocates) before the loop.
  const rac::PandaPayloadScenario sc = rac::panda_payload_scenario();
  const double dt = sc.controller.dt;
  const long periods = std::lround(duration / dt);
  if (periods < 2) return usage(argv[0]);
  using Controller = rac::TaskController<rac::ChainModel<7>, rac::Position3>;
  Controller ctrl(rac::ChainModel<7>(rac::SerialChain<7>(sc.arm).scaled(sc.nominal_scale), sc.unknown),
                  sc.controller);

  // The plant: the true arm, with the scenario's friction on top of the URDF's damping.
  rac::ChainDescription truth = sc.arm;
  for (int j = 0; j < 7; ++j) {
    truth.joints[static_cast<std::size_t>(j)].damping += sc.friction.viscous[j];
    truth.joints[static_cast<std::size_t>(j)].friction += sc.friction.coulomb[j];
  }
  rac::ChainPlantConfig pc;
  pc.dt = dt;
  pc.substeps = sc.substeps;
  pc.coulomb_eps = sc.friction.eps;
  rac::ChainPlant<7> plant(rac::SerialChain<7>(truth), pc);
  plant.reset(sc.q0, sc.qd0);
  if (sc.payload_enabled) plant.attach_payload(sc.payload, sc.payload_time);
  rac::SerialChain<7> fk_arm(sc.arm);
  rac::ChainData<7> fk_data;

  std::vector<long long> wake(static_cast<std::size_t>(periods));
  std::vector<double> step_us(static_cast<std::size_t>(periods)), plant_us(static_cast<std::size_t>(periods));
  const long long period_ns = std::llround(dt * 1e9);

  const bool locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
  sched_param sp{};
  sp.sched_priority = 80;
  const bool fifo = sched_setscheduler(0, SCHED_FIFO, &sp) == 0;

  long overruns = 0;
  std::uint32_t status_union = 0, plant_status = 0;
  double max_e_after_1s = 0.0;
  Eigen::Vector3d e_final = Eigen::Vector3d::Zero();
  Controller::Measurement m;
  long long deadline = now_ns() + period_ns;
  for (long k = 0; k < periods; ++k) {
    const timespec ts = from_ns(deadline);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
      // EINTR: sleep again to the same absolute deadline
    }
    const long long start = now_ns();
    wake[static_cast<std::size_t>(k)] = start;

    // Measure (perfect joint sensors), control, actuate.
    const double t = static_cast<double>(k) * dt;
    m.q = plant.q();
    m.qd = plant.qd();
    const rac::TaskReference r = sc.path(t);
    const Controller::Output& out = ctrl.step(m, r);
    const long long after_step = now_ns();
    status_union |= out.status;
    plant_status |= plant.step(out.tau);  // the simulated arm over the coming period
    const long long end = now_ns();

    // Task error of the true tip (for the report, outside the timed step).
    rac::forward_kinematics(fk_arm, fk_data, m.q);
    e_final = r.p - fk_data.oMtip.p;
    if (t >= 1.0) max_e_after_1s = std::max(max_e_after_1s, e_final.norm());

    step_us[static_cast<std::size_t>(k)] = 1e-3 * static_cast<double>(after_step - start);
    plant_us[static_cast<std::size_t>(k)] = 1e-3 * static_cast<double>(end - after_step);
    deadline += period_ns;
    if (end > deadline) {
      ++overruns;
      while (deadline < end) deadline += period_ns;  // skip missed releases instead of bursting
    }
  }

  std::vector<double> jitter_us;
  jitter_us.reserve(static_cast<std::size_t>(periods - 1));
  for (long k = 1; k < periods; ++k)
    jitter_us.push_back(1e-3 * static_cast<double>(wake[k] - wake[k - 1] - period_ns));
  std::sort(jitter_us.begin(), jitter_us.end());
  std::sort(step_us.begin(), step_us.end());
  std::sort(plant_us.begin(), plant_us.end());

  std::printf("panda_loop: %s, %ld periods of %.3f ms (%.3f s), payload %.1f kg at %.1f s (not told to the controller)\n",
              sc.name.c_str(), periods, dt * 1e3, static_cast<double>(periods) * dt, sc.payload[0], sc.payload_time);
  std::printf("  scheduling: SCHED_FIFO %s, mlockall %s\n", fifo ? "on" : "unavailable (not root?)",
              locked ? "on" : "unavailable");
  std::printf("  step compute time [us]: median %.2f  p99 %.2f  max %.2f\n", quantile(step_us, 0.5),
              quantile(step_us, 0.99), step_us.back());
  std::printf("  plant step (simulated robot, %d RK4 substeps) [us]: median %.2f  max %.2f\n", sc.substeps,
              quantile(plant_us, 0.5), plant_us.back());
  std::printf("  period jitter [us] (actual period - %.0f us): min %.1f  median %.1f  p99 %.1f  max %.1f\n",
              static_cast<double>(period_ns) * 1e-3, jitter_us.front(), quantile(jitter_us, 0.5),
              quantile(jitter_us, 0.99), jitter_us.back());
  std::printf("  overruns: %ld\n", overruns);
  std::printf("  tracking error: final |e| = %.3f mm, max |e| after 1 s = %.3f mm; P_hat[0] = %.3f (%d parameters adapted)\n",
              e_final.norm() * 1e3, max_e_after_1s * 1e3, ctrl.num_parameters() > 0 ? ctrl.P_hat()[0] : 0.0,
              ctrl.num_parameters());
  std::printf("  status: controller bits seen 0x%02x (%s), plant bits 0x%02x\n", static_cast<unsigned>(status_union),
              rac::status::is_fault(status_union) ? "FAULT" : "no fault", static_cast<unsigned>(plant_status));
  return rac::status::is_fault(status_union) || rac::status::is_fault(plant_status) ? 1 : 0;
}

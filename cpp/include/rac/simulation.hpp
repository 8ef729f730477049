// rac/simulation.hpp: the closed loop (docs/errata.md, C10): the controller sampled at
// its period with zero-order hold, the plant integrated by RK4 between samples,
// X measured from the plant's true kinematics through a sensor model, every signal
// logged into buffers sized once for the run, divergence detected and reported.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "rac/controller.hpp"
#include "rac/path.hpp"
#include "rac/filters.hpp"
#include "rac/plant.hpp"
#include "rac/sensor.hpp"

namespace rac {

/// What the controller sees of the plant. Defaults: perfect, undelayed.
struct SensorModel {
  int delay_samples = 0;             ///< measurement delay in controller periods
  double x_noise_std = 0.0;          ///< Gaussian noise on each component of X [m]
  double encoder_resolution = 0.0;   ///< joint-angle quantisation step [rad]; 0 = none
  std::uint64_t seed = 1;            ///< seed of the noise (runs are reproducible)
  bool measure_x_dot = false;        ///< pass X_dot measured (true J qd) instead of J qd from the controller
  XFilterConfig x_filter;            ///< filter stage between sensor (after the delay) and controller (rac/filters.hpp)
  // A sensor dropout (docs/faults.md): for t in [dropout_start, dropout_start +
  // dropout_duration) the task-space sensor returns NaN for X (and X_dot), and with
  // dropout_joints the encoders return NaN for q and qd too. 0 s = no dropout.
  double dropout_start = 0.0;        ///< [s]
  double dropout_duration = 0.0;     ///< [s]
  bool dropout_joints = false;       ///< the joint measurements drop out as well

  bool dropout_at(double t) const noexcept {
    return dropout_duration > 0.0 && t >= dropout_start && t < dropout_start + dropout_duration;
  }
};

/// A change of the plant during the run: m1, m2 scaled at `time` (a payload).
struct PayloadEvent {
  bool enabled = false;
  double time = 5.0;        ///< [s]
  double m1_scale = 1.0;
  double m2_scale = 1.5;
};

/// Bytes one row of a SimulationLog holds: t, q, qd, X, Xd, e, tau, P_hat, V (19
/// doubles) and the status word.
constexpr std::size_t kLogBytesPerRow = 19 * sizeof(double) + sizeof(std::uint32_t);
/// Controller periods one run may ask for (1e10: 115 days at 1 kHz, hours of CPU).
constexpr double kMaxSteps = 1e10;

/// Everything one closed-loop run needs.
struct Scenario {
  ArmParameters arm = table1_arm();  ///< true arm (Table 1)
  UnstructuredTerms terms;           ///< friction and disturbance (Table 1)
  ControllerConfig controller;       ///< Table 2 by default
  Path path;                         ///< circle of docs/errata.md C10
  PlantState initial;                ///< q(0), qd(0)
  int substeps = 1;                  ///< RK4 steps per controller period
  SensorModel sensor;
  PayloadEvent payload;
  double duration = 10.0;            ///< [s]
  int log_every = 1;                 ///< keep every n-th sample (decimation for long runs)
  double max_joint_speed = 100.0;    ///< |qd| beyond this counts as divergence [rad/s]
  double max_log_bytes = kDefaultMaxLogBytes;  ///< memory budget of the run's log [bytes] (4 GiB); validate() refuses more

  /// Controller periods of the run (a validated scenario).
  std::size_t steps() const noexcept {
    return static_cast<std::size_t>(std::llround(duration / controller.dt));
  }
  /// Rows of its log: every log_every-th period from k = 0.
  std::size_t log_rows() const noexcept { return steps() / static_cast<std::size_t>(log_every) + 1; }

  void validate() const {
    arm.validate("Scenario.arm");
    terms.validate("Scenario.terms");
    controller.validate();
    path.validate("Scenario.path");
    auto need = [](bool ok, const char* name, const char* rule) {
      if (!ok) throw std::invalid_argument(std::string("Scenario.") + name + " " + rule);
    };
    need(all_finite(initial.q) && all_finite(initial.qd), "initial", "must be finite");
    need(substeps >= 1 && substeps <= 1000, "substeps", "must be in [1, 1000]");
    need(sensor.delay_samples >= 0 && sensor.delay_samples <= 10000, "sensor.delay_samples", "must be in [0, 10000]");
    need(std::isfinite(sensor.x_noise_std) && sensor.x_noise_std >= 0.0, "sensor.x_noise_std", "must be finite and >= 0");
    need(std::isfinite(sensor.encoder_resolution) && sensor.encoder_resolution >= 0.0, "sensor.encoder_resolution",
         "must be finite and >= 0");
    sensor.x_filter.validate("Scenario.sensor.x_filter");
    need(std::isfinite(payload.time), "payload.time", "must be finite");
    need(std::isfinite(payload.m1_scale) && payload.m1_scale > 0.0, "payload.m1_scale", "must be finite and > 0");
    need(std::isfinite(payload.m2_scale) && payload.m2_scale > 0.0, "payload.m2_scale", "must be finite and > 0");
    need(std::isfinite(duration) && duration > 0.0 && duration <= 1e6, "duration", "must be finite, > 0 and <= 1e6 s");
    need(log_every >= 1, "log_every", "must be >= 1");
    need(std::isfinite(max_joint_speed) && max_joint_speed > 0.0, "max_joint_speed", "must be finite and > 0");
    need(std::isfinite(sensor.dropout_start) && sensor.dropout_start >= 0.0, "sensor.dropout_start",
         "must be finite and >= 0");
    need(std::isfinite(sensor.dropout_duration) && sensor.dropout_duration >= 0.0, "sensor.dropout_duration",
         "must be finite and >= 0");
    need(std::isfinite(max_log_bytes) && max_log_bytes > 0.0, "max_log_bytes", "must be finite and > 0");
    // What the run asks for, counted in double before any integer conversion (steps()
    // would overflow for dt = 1e-300).
    const double steps_d = std::round(duration / controller.dt);
    if (!(steps_d >= 1.0))  // a run of no period is one logged row and every metric NaN: refused
      throw std::invalid_argument("Scenario.duration " + fmt_g(duration) +
                                  " s must be at least one controller period (controller.dt = " +
                                  fmt_g(controller.dt) + " s)");
    if (!(steps_d <= kMaxSteps))
      throw std::invalid_argument("Scenario.duration / controller.dt = " + fmt_g(duration) + " s / " +
                                  fmt_g(controller.dt) + " s = " + fmt_g(steps_d) +
                                  " periods, above the 1e10 one run may take (raise controller.dt)");
    const double rows = std::floor(steps_d / log_every) + 1.0;
    const double bytes = rows * static_cast<double>(kLogBytesPerRow);
    if (!(bytes <= max_log_bytes))
      throw std::invalid_argument("Scenario.duration, controller.dt and log_every ask for a log of " + fmt_g(rows) +
                                  " rows x " + std::to_string(kLogBytesPerRow) + " B = " + fmt_g(bytes) +
                                  " bytes (" + fmt_g(bytes / 1073741824.0) + " GiB), above Scenario.max_log_bytes = " +
                                  fmt_g(max_log_bytes) + " bytes (raise log_every or max_log_bytes)");
  }

 private:
  static std::string fmt_g(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.6g", v);
    return b;
  }
};

enum class Divergence : int { none = 0, non_finite_state = 1, speed_bound = 2 };

inline const char* divergence_name(Divergence d) noexcept {
  switch (d) {
    case Divergence::none: return "none";
    case Divergence::non_finite_state: return "non-finite plant state";
    case Divergence::speed_bound: return "joint speed beyond max_joint_speed";
  }
  return "unknown";
}

/// Logged signals, row-major, one row per kept sample. Sized once before the loop;
/// after a divergence `n` is the number of rows actually written.
struct SimulationLog {
  std::size_t n = 0;
  std::vector<double> t;       ///< [s]              (n)
  std::vector<double> q;       ///< [rad]            (n x 2)
  std::vector<double> qd;      ///< [rad/s]          (n x 2)
  std::vector<double> X;       ///< true X [m]       (n x 2)
  std::vector<double> Xd;      ///< [m]              (n x 2)
  std::vector<double> e;       ///< Xd - X true [m]  (n x 2)
  std::vector<double> tau;     ///< applied [N m]    (n x 2)
  std::vector<double> P_hat;   ///<                  (n x 5)
  std::vector<double> V;       ///< eq. (28)         (n)
  std::vector<std::uint32_t> status;  ///< bits of rac::status (n)
  bool diverged = false;
  bool interrupted = false;        ///< run() was asked to stop (its `stop` returned true) before the end
  double divergence_time = std::numeric_limits<double>::quiet_NaN();
  Divergence reason = Divergence::none;
  std::uint32_t status_union = 0;  ///< OR of every sample's status, logged or not
  double dt = 0.0;                 ///< controller period [s]

  /// Size every signal for `rows` rows. Storage already there is kept as it is, not
  /// zeroed again (a recycled log is written over by the run); rows from n on carry no
  /// meaning.
  void resize_rows(std::size_t rows) {
    for_each_signal(*this, [rows](auto& v, std::size_t width) { v.resize(width * rows); });
  }
  /// The same, for a log that may be gigabytes: each signal's storage is reserved in one
  /// allocation (not touched, so it costs no page faults), then grown and zero-filled
  /// 2^16 rows at a time, asking `stop()` (noexcept) between two chunks whether to give
  /// up: a Ctrl-C need not wait seconds for the fill. Returns false when stopped (the
  /// sizes are then those reached). May throw std::bad_alloc from the reservation.
  template <typename Stop>
  bool resize_rows(std::size_t rows, Stop&& stop) {
    if (t.size() >= rows) {
      resize_rows(rows);
      return true;
    }
    for_each_signal(*this, [rows](auto& v, std::size_t width) { v.reserve(width * rows); });
    constexpr std::size_t kChunkRows = std::size_t{1} << 16;
    for (std::size_t r = t.size(); r < rows;) {
      r = std::min(rows, r + kChunkRows);
      resize_rows(r);
      if (r < rows && stop()) return false;
    }
    return true;
  }
  /// Bytes the vectors hold (their capacity), e.g. to bound a pool of recycled logs.
  std::size_t capacity_bytes() const noexcept {
    std::size_t b = 0;
    for_each_signal(*this, [&b](const auto& v, std::size_t) { b += sizeof(v[0]) * v.capacity(); });
    return b;
  }
  /// Trim to the first `rows` rows (the capacity stays).
  void shrink(std::size_t rows) {
    n = rows;
    resize_rows(rows);
  }

 private:
  /// f(signal, values per row) for every logged signal of `L` (const or not), in the
  /// order above.
  template <typename Log, typename F>
  static void for_each_signal(Log& L, F&& f) {
    f(L.t, 1);
    f(L.q, 2);
    f(L.qd, 2);
    f(L.X, 2);
    f(L.Xd, 2);
    f(L.e, 2);
    f(L.tau, 2);
    f(L.P_hat, 5);
    f(L.V, 1);
    f(L.status, 1);
  }
};

// The noise: rac::Gaussian (rac/sensor.hpp), the one random source of every closed loop.

/// Measurement the sensor model makes of the plant's true state.
inline Measurement measure(const Plant& plant, const SensorModel& s, Gaussian& noise) noexcept {
  Measurement m;
  const PlantState& x = plant.state();
  m.q = x.q;
  if (s.encoder_resolution > 0.0)
    for (int i = 0; i < 2; ++i) m.q[i] = s.encoder_resolution * std::round(x.q[i] / s.encoder_resolution);
  m.qd = x.qd;
  m.X = plant.X();
  if (s.x_noise_std > 0.0) {
    m.X[0] += s.x_noise_std * noise();
    m.X[1] += s.x_noise_std * noise();
  }
  m.has_X_dot = s.measure_x_dot;
  if (s.measure_x_dot) m.X_dot = plant.X_dot();
  return m;
}

/// `c` without the controller-side V diagnostic (the closed loop logs its own V).
inline ControllerConfig without_v(ControllerConfig c) noexcept {
  c.has_true_parameters = false;
  return c;
}

/// The closed loop as a stepper: construct (allocates the log and the delay line),
/// then run(). Separated so that benchmarks and tests can rerun without reallocating.
class Simulation {
 public:
  explicit Simulation(const Scenario& sc) : Simulation(sc, SimulationLog{}) {}

  /// As above, but the log is written into `storage`'s vectors (their capacity is kept):
  /// a caller running many scenarios can recycle old logs instead of faulting in fresh
  /// memory for every run.
  // The log's V is computed here, once per logged row, from the plant's true state; the
  // controller's own V (has_true_parameters) would be a second evaluation nobody reads.
  Simulation(const Scenario& sc, SimulationLog&& storage) : sc_(sc), ctrl_((sc.validate(), without_v(sc.controller))),
      plant_(sc.arm, sc.terms, sc.substeps), log_(std::move(storage)) {
    steps_ = sc_.steps();
    rows_ = sc_.log_rows();
    delay_.assign(static_cast<std::size_t>(sc_.sensor.delay_samples) + 1, Measurement{});
    delay_trig_.assign(delay_.size(), Trig{});
    xf_ = XFilter(sc_.sensor.x_filter);
    log_.resize_rows(rows_);
  }

  /// Run the whole scenario from its initial state; returns the log.
  const SimulationLog& run() noexcept {
    return run([]() noexcept { return false; });
  }

  /// Periods between two calls of run()'s `stop` (about 0.25 ms of a 1 kHz run).
  static constexpr std::size_t kPollPeriods = 1024;

  /// The same, asking `stop()` every kPollPeriods periods whether to end early (a
  /// Ctrl-C, a failed sibling run of a batch): then log().interrupted is set and the
  /// log holds the rows written so far. `stop` must be noexcept.
  template <typename Stop>
  const SimulationLog& run(Stop&& stop) noexcept {
    const double dt = sc_.controller.dt;
    ctrl_.reset();
    xf_.reset();
    Plant& p = plant_;
    p.set_masses(sc_.arm.m1, sc_.arm.m2);
    p.set_state(sc_.initial);
    p.set_time(0.0);
    Gaussian noise(sc_.sensor.seed);
    const Vec5 theta_k = ctrl_.theta_known();
    bool payload_done = !sc_.payload.enabled;
    const std::size_t D = delay_.size();
    SimulationLog& L = log_;
    L.diverged = false;
    L.interrupted = false;
    L.divergence_time = std::numeric_limits<double>::quiet_NaN();
    L.reason = Divergence::none;
    L.status_union = 0;
    L.dt = dt;
    std::size_t row = 0;
    const std::size_t every = static_cast<std::size_t>(sc_.log_every);
    // Ring indices k mod D (write) and (k + 1) mod D (read), and k mod every, kept
    // as counters: no integer division on the loop.
    std::size_t slot_w = 0, slot_r = D > 1 ? 1 : 0, log_phase = 0;
    const bool quantised = sc_.sensor.encoder_resolution > 0.0;
    for (std::size_t k = 0;; ++k) {
      const double t = static_cast<double>(k) * dt;
      if (!payload_done && t >= sc_.payload.time) {
        p.set_masses(sc_.arm.m1 * sc_.payload.m1_scale, sc_.arm.m2 * sc_.payload.m2_scale);
        payload_done = true;
      }
      // Delay line: slot k mod D receives the current measurement; the controller
      // reads the one taken delay_samples periods ago (the initial one at first).
      // trig(m.q) travels with the measurement (the plant's own unless quantised).
      if ((k & (kPollPeriods - 1)) == kPollPeriods - 1 && stop()) {
        L.interrupted = true;
        break;
      }
      Measurement now = measure(p, sc_.sensor, noise);
      if (sc_.sensor.dropout_at(t)) {
        constexpr double nan = std::numeric_limits<double>::quiet_NaN();
        now.X.setConstant(nan);
        now.X_dot.setConstant(nan);
        if (sc_.sensor.dropout_joints) {
          now.q.setConstant(nan);
          now.qd.setConstant(nan);
        }
      }
      const Trig now_trig = quantised ? trig(now.q) : p.state_trig();
      if (k == 0) {
        for (auto& slot : delay_) slot = now;
        for (auto& slot : delay_trig_) slot = now_trig;
      }
      delay_[slot_w] = now;
      delay_trig_[slot_w] = now_trig;
      const Measurement& m_raw = delay_[slot_r];
      const Trig& m_trig = delay_trig_[slot_r];
      slot_w = slot_w + 1 == D ? 0 : slot_w + 1;
      slot_r = slot_r + 1 == D ? 0 : slot_r + 1;
      const Measurement& m = xf_.active() ? xf_.apply(m_raw, dt) : m_raw;
      const Reference ref = sc_.path(t);
      const Vec5 P_used = ctrl_.P_hat();
      // A filter that changed q (bitwise) gets its sines computed afresh.
      const ControlOutput& out = (&m == &m_raw || std::memcmp(m.q.data(), m_raw.q.data(), sizeof(double) * 2) == 0)
                                     ? ctrl_.step(m, ref, m_trig)
                                     : ctrl_.step(m, ref);
      L.status_union |= out.status;

      const bool log_now = log_phase == 0;
      log_phase = log_phase + 1 == every ? 0 : log_phase + 1;
      if (log_now) {
        const PlantState& x = p.state();
        const Vec2 X = p.X();
        L.t[row] = t;
        for (int i = 0; i < 2; ++i) {
          L.q[2 * row + i] = x.q[i];
          L.qd[2 * row + i] = x.qd[i];
          L.X[2 * row + i] = X[i];
          L.Xd[2 * row + i] = ref.Xd[i];
          L.e[2 * row + i] = ref.Xd[i] - X[i];
          L.tau[2 * row + i] = out.tau[i];
        }
        // Logged P_hat is the estimate used at this sample (before its update).
        for (int i = 0; i < 5; ++i) L.P_hat[5 * row + i] = P_used[i];
        const Vec2 eq = ref.Xd - X;
        L.V[row] = status::is_fault(out.status)
                       ? std::numeric_limits<double>::quiet_NaN()
                       : ctrl_.lyapunov(eq, out.Z_q, mass_matrix(p.theta_true(), p.state_trig()),
                                        (p.theta_true() - theta_k) - P_used);
        L.status[row] = out.status;
        ++row;
      }
      if (k >= steps_) break;
      p.step(out.tau, dt);
      const PlantState& x = p.state();
      if (!(all_finite(x.q) && all_finite(x.qd))) {
        L.diverged = true;
        L.reason = Divergence::non_finite_state;
      } else if (x.qd.cwiseAbs().maxCoeff() > sc_.max_joint_speed) {
        L.diverged = true;
        L.reason = Divergence::speed_bound;
      }
      if (L.diverged) {
        L.divergence_time = static_cast<double>(k + 1) * dt;
        break;
      }
    }
    L.n = row;
    return L;
  }

  SimulationLog& log() noexcept { return log_; }
  const Scenario& scenario() const noexcept { return sc_; }
  std::size_t steps() const noexcept { return steps_; }
  std::size_t rows() const noexcept { return rows_; }

 private:
  Scenario sc_;
  Controller ctrl_;
  Plant plant_;
  std::size_t steps_ = 0, rows_ = 0;
  std::vector<Measurement> delay_;
  std::vector<Trig> delay_trig_;  ///< trig(q) of each delay_ slot
  SimulationLog log_;
  XFilter xf_;
};

/// Run a scenario and return its log, trimmed to the rows written.
inline SimulationLog simulate(const Scenario& sc) {
  Simulation s(sc);
  s.run();
  SimulationLog out = std::move(s.log());
  out.shrink(out.n);
  return out;
}

}  // namespace rac

// rac/study.hpp: figures of merit of a closed-loop run computed from its log, for the
// comparison and robustness study (docs/study.md). The definitions are those of
// rac.results.Summary (python/rac/results.py), to the last bit where the arithmetic
// allows (sums in a different order differ by rounding only):
//
//   settle_time   first logged t after which both |e_i| < threshold to the end
//                 (NaN if they never do or the run diverged)
//   max_error_mm  max |e_i| over rows with t >= after, per axis
//   rms_error_mm  sqrt(mean e_i^2) over rows with t >= after, per axis
//   peak_tau_Nm   max |tau_i| over the run, per joint
//   chattering_Nm mean |tau_i[k] - tau_i[k-1]| over rows k >= 1 with t >= chatter_from
//   success       not diverged, no fault sample, settle_time <= after
//
// run_metrics() allocates nothing: the only buffers are the Simulation's own log.
#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <exception>
#include <limits>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "rac/batch.hpp"
#include "rac/simulation.hpp"

namespace rac {

struct MetricsOptions {
  double threshold_mm = 1.0;   ///< success threshold on each task error [mm]
  double after_s = 1.0;        ///< settling time: errors must stay below threshold from here [s]
  double chatter_from_s = 0.1; ///< chattering counted from here [s]
};

struct RunMetrics {
  double settle_time_s = std::numeric_limits<double>::quiet_NaN();
  double max_error_mm[2] = {NAN, NAN};
  double rms_error_mm[2] = {NAN, NAN};
  double peak_tau_Nm[2] = {NAN, NAN};
  double chattering_Nm[2] = {NAN, NAN};
  bool diverged = false;
  double divergence_time_s = std::numeric_limits<double>::quiet_NaN();
  int divergence_reason = 0;     ///< Divergence
  std::int64_t fault_samples = 0;
  std::uint32_t status_union = 0;
  double duration_s = 0.0;       ///< last logged t
  bool success = false;
};

/// Metrics of a finished run's log (rows 0..L.n-1). noexcept, no allocation.
inline RunMetrics metrics_from_log(const SimulationLog& L, const MetricsOptions& o) noexcept {
  RunMetrics r;
  const std::size_t n = L.n;
  r.diverged = L.diverged;
  r.divergence_time_s = L.divergence_time;
  r.divergence_reason = static_cast<int>(L.reason);
  r.status_union = L.status_union;
  r.duration_s = n ? L.t[n - 1] : 0.0;
  if (n == 0) return r;
  // Settle: index after the last row where either |e| (mm) >= threshold.
  std::size_t last_over = n;  // n = none
  double sq[2] = {0.0, 0.0}, mx[2] = {0.0, 0.0}, pk[2] = {0.0, 0.0}, ch[2] = {0.0, 0.0};
  std::size_t n_late = 0, n_ch = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = L.t[k];
    bool over = false;
    for (int i = 0; i < 2; ++i) {
      const double e = std::abs(1e3 * L.e[2 * k + i]);
      if (e >= o.threshold_mm) over = true;
      if (t >= o.after_s) {
        sq[i] += e * e;
        mx[i] = std::max(mx[i], e);
      }
      pk[i] = std::max(pk[i], std::abs(L.tau[2 * k + i]));
      if (k >= 1 && t >= o.chatter_from_s) ch[i] += std::abs(L.tau[2 * k + i] - L.tau[2 * (k - 1) + i]);
    }
    if (over) last_over = k;
    if (t >= o.after_s) ++n_late;
    if (k >= 1 && t >= o.chatter_from_s) ++n_ch;
    if (status::is_fault(L.status[k])) ++r.fault_samples;
  }
  if (L.diverged) r.settle_time_s = std::numeric_limits<double>::quiet_NaN();
  else if (last_over == n) r.settle_time_s = L.t[0];
  else if (last_over == n - 1) r.settle_time_s = std::numeric_limits<double>::quiet_NaN();
  else r.settle_time_s = L.t[last_over + 1];
  for (int i = 0; i < 2; ++i) {
    if (n_late) {
      r.max_error_mm[i] = mx[i];
      r.rms_error_mm[i] = std::sqrt(sq[i] / static_cast<double>(n_late));
    }
    r.peak_tau_Nm[i] = pk[i];
    if (n_ch) r.chattering_Nm[i] = ch[i] / static_cast<double>(n_ch);
  }
  r.success = !r.diverged && r.fault_samples == 0 && std::isfinite(r.settle_time_s) && r.settle_time_s <= o.after_s;
  return r;
}

/// Run one scenario and return only its metrics (the log is freed on return).
/// Throws std::invalid_argument for an invalid scenario and std::bad_alloc when its
/// log cannot be allocated. With `stop`, the run ends early once *stop is true.
inline RunMetrics run_metrics(const Scenario& sc, const MetricsOptions& o, const std::atomic<bool>* stop = nullptr) {
  Simulation sim(sc);
  if (stop) sim.run([stop]() noexcept { return stop->load(std::memory_order_relaxed); });
  else sim.run();
  return metrics_from_log(sim.log(), o);
}

/// Run scenarios on a pool of `threads` std::threads; out[i] = metrics of scs[i].
/// A scenario that throws (invalid, or a log that cannot be allocated) stops the
/// batch with a BatchError naming it (run_batch). `done` (optional) counts finished
/// runs, for progress reporting; `stop` (optional) ends the batch early.
inline void run_metrics_batch(const std::vector<Scenario>& scs, const MetricsOptions& o, int threads,
                              std::vector<RunMetrics>& out, std::atomic<std::size_t>* done = nullptr,
                              std::atomic<bool>* stop = nullptr) {
  out.assign(scs.size(), RunMetrics{});
  std::atomic<bool> own_stop{false};
  std::atomic<bool>& s = stop ? *stop : own_stop;
  run_batch(scs.size(), threads, s, [&](std::size_t i) { out[i] = run_metrics(scs[i], o, &s); }, done);
}

}  // namespace rac

// bench/harness.hpp: a small latency harness for sub-microsecond calls.
//
// Two measurements per benchmark, both after a warm-up:
//  - batch:  the call is timed in batches of kBatch back-to-back calls and the batch
//            time is divided by kBatch (the timer's cost is amortised away). The
//            median of these per-call values is the figure to quote.
//  - single: every call is timed alone and the timer's own cost (median of
//            back-to-back reads) is subtracted. This gives the tail (p99, p99.9,
//            max: preemption, interrupts, cache misses); its median is biased by the
//            timer's jitter (a few ns).
// The timer is rdtsc fenced by lfence on x86-64 (calibrated against steady_clock),
// steady_clock elsewhere. Allocations are counted by the malloc interposition of
// alloc_count.hpp while the timed loops run.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#if defined(__x86_64__) || defined(_M_X64)
#include <x86intrin.h>
#define RAC_BENCH_RDTSC 1
#endif

#include "alloc_count.hpp"  // tests/cpp/alloc_count.hpp

namespace rac_bench {

/// Keep `v` alive and opaque to the optimiser (as benchmark::DoNotOptimize).
template <typename T>
inline void do_not_optimize(T const& v) {
  asm volatile("" : : "g"(&v) : "memory");
}

inline std::uint64_t ticks() noexcept {
#ifdef RAC_BENCH_RDTSC
  _mm_lfence();
  const std::uint64_t t = __rdtsc();
  _mm_lfence();
  return t;
#else
  return static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
#endif
}

inline const char* timer_name() noexcept {
#ifdef RAC_BENCH_RDTSC
  return "rdtsc between lfence, calibrated against std::chrono::steady_clock";
#else
  return "std::chrono::steady_clock";
#endif
}

/// Nanoseconds per tick, measured over ~200 ms.
inline double calibrate_ns_per_tick() {
#ifdef RAC_BENCH_RDTSC
  using clk = std::chrono::steady_clock;
  const auto c0 = clk::now();
  const std::uint64_t t0 = ticks();
  while (clk::now() - c0 < std::chrono::milliseconds(200)) {
  }
  const auto c1 = clk::now();
  const std::uint64_t t1 = ticks();
  return std::chrono::duration<double, std::nano>(c1 - c0).count() / static_cast<double>(t1 - t0);
#else
  return 1.0 * std::chrono::steady_clock::period::num * 1e9 / std::chrono::steady_clock::period::den;
#endif
}

/// When and under what load the run started (captured once, by the first Harness).
struct RunStart {
  std::string date_utc;      ///< ISO 8601, e.g. 2026-12-18T17:40:00Z
  std::string load_average;  ///< the first three fields of /proc/loadavg ("n/a" elsewhere)
};

inline const RunStart& run_start() {
  static const RunStart s = [] {
    RunStart r;
    const std::time_t t = std::time(nullptr);
    char b[32];
    std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
    r.date_utc = b;
    std::ifstream f("/proc/loadavg");
    std::string a, b1, c;
    if (f >> a >> b1 >> c) r.load_average = a + " " + b1 + " " + c;
    else r.load_average = "n/a";
    return r;
  }();
  return s;
}

struct Stats {
  double min = 0, median = 0, p99 = 0, p999 = 0, max = 0, mean = 0;
  std::size_t samples = 0;
};

inline Stats stats_of(std::vector<double>& v) {
  Stats s;
  s.samples = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  auto q = [&](double p) { return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))]; };
  s.min = v.front();
  s.median = q(0.5);
  s.p99 = q(0.99);
  s.p999 = q(0.999);
  s.max = v.back();
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  return s;
}

struct Result {
  std::string name, group, note;
  Stats batch;   ///< per-call ns from batches of `batch_size` calls
  Stats single;  ///< per-call ns from single-call timings minus the timer cost
  long calls = 0;
  int batch_size = 0;
  long allocations = 0;
  std::vector<double> round_medians;  ///< run_interleaved: the batch median of each round
  std::string interleaved_with;       ///< run_interleaved: the benchmarks of the rounds, in order
};

class Harness {
 public:
  static constexpr int kBatch = 16;

  Harness() : ns_per_tick_((run_start(), calibrate_ns_per_tick())) {
    std::vector<double> d(1000000);
    for (auto& x : d) {
      const std::uint64_t a = ticks();
      const std::uint64_t b = ticks();
      x = static_cast<double>(b - a);
    }
    timer_ = stats_of(d);
    timer_ticks_ = timer_.median;
    for (double* p : {&timer_.min, &timer_.median, &timer_.p99, &timer_.p999, &timer_.max, &timer_.mean})
      *p *= ns_per_tick_;
    single_.resize(1 << 20);
    batches_.resize(1 << 20);
  }

  double ns_per_tick() const noexcept { return ns_per_tick_; }
  const Stats& timer_cost_ns() const noexcept { return timer_; }

  /// Time f() (which must feed its output into its next input): `calls` calls in
  /// batches plus `calls` single-call timings, after `warmup` untimed calls.
  template <typename F>
  Result run(const std::string& group, const std::string& name, F&& f, long calls = 1 << 20, long warmup = 1 << 16,
             const std::string& note = "") {
    for (long i = 0; i < warmup; ++i) f();
    const long nb = calls / kBatch;
    if (static_cast<long>(batches_.size()) < nb) batches_.resize(static_cast<std::size_t>(nb));
    if (static_cast<long>(single_.size()) < calls) single_.resize(static_cast<std::size_t>(calls));
    Result r;
    r.group = group;
    r.name = name;
    r.note = note;
    r.calls = calls;
    r.batch_size = kBatch;
    rac_alloc_count::start();
    sample(f, nb, calls, batches_.data(), single_.data());
    r.allocations = rac_alloc_count::stop();
    std::vector<double> bv(batches_.begin(), batches_.begin() + nb);
    std::vector<double> sv(single_.begin(), single_.begin() + calls);
    r.batch = stats_of(bv);
    r.single = stats_of(sv);
    print(r);
    return r;
  }

  /// Time several calls interleaved, so that the machine's drift (a shared VM's slow
  /// phases come and go within seconds) hits them alike: `rounds` rounds, each running
  /// every f in turn (A B C, A B C, ...) for calls / rounds batched and calls / rounds
  /// single calls, after a warm-up of each (`warmup` calls before the first round,
  /// warmup / rounds, at least 1024, at the start of each round). Each Result pools the
  /// samples of all rounds (median, tails) and keeps the batch median of every round
  /// (round_medians), from which ratios are taken per round (bench/report.py: the
  /// median of the per-round ratios). ids: (group, name) per f, in order.
  template <typename... F>
  std::vector<Result> run_interleaved(const std::vector<std::pair<std::string, std::string>>& ids, int rounds,
                                      long calls, long warmup, const std::vector<std::string>& notes, F&&... fs) {
    constexpr std::size_t n = sizeof...(F);
    std::vector<Result> out(n);
    std::string order;
    for (std::size_t k = 0; k < n; ++k) order += (k ? " | " : "") + ids[k].first + "/" + ids[k].second;
    const long per = std::max<long>(kBatch, calls / rounds / kBatch * kBatch);
    const long nb = per / kBatch;
    std::vector<std::vector<double>> bv(n), sv(n);
    for (std::size_t k = 0; k < n; ++k) {
      out[k].group = ids[k].first;
      out[k].name = ids[k].second;
      out[k].note = k < notes.size() ? notes[k] : "";
      out[k].calls = per * rounds;
      out[k].batch_size = kBatch;
      out[k].interleaved_with = order + " (" + std::to_string(rounds) + " rounds)";
      bv[k].resize(static_cast<std::size_t>(nb * rounds));
      sv[k].resize(static_cast<std::size_t>(per * rounds));
    }
    const long round_warmup = std::max(1L << 10, warmup / rounds);
    auto one = [&](std::size_t k, auto& f, int round) {
      for (long i = 0; i < (round == 0 ? warmup : round_warmup); ++i) f();
      double* b = bv[k].data() + static_cast<std::size_t>(nb) * round;
      rac_alloc_count::start();
      sample(f, nb, per, b, sv[k].data() + static_cast<std::size_t>(per) * round);
      out[k].allocations += rac_alloc_count::stop();
      std::vector<double> rb(b, b + nb);
      out[k].round_medians.push_back(stats_of(rb).median);
    };
    for (int round = 0; round < rounds; ++round) {
      std::size_t k = 0;
      (one(k++, fs, round), ...);
    }
    for (std::size_t k = 0; k < n; ++k) {
      out[k].batch = stats_of(bv[k]);
      out[k].single = stats_of(sv[k]);
      print(out[k]);
    }
    return out;
  }

  /// Time f() for long calls (>= 10 us) one by one with steady_clock.
  template <typename F>
  Result run_long(const std::string& group, const std::string& name, F&& f, long calls, long warmup,
                  const std::string& note = "") {
    using clk = std::chrono::steady_clock;
    for (long i = 0; i < warmup; ++i) f();
    std::vector<double> v(static_cast<std::size_t>(calls));
    Result r;
    r.group = group;
    r.name = name;
    r.note = note;
    r.calls = calls;
    r.batch_size = 1;
    rac_alloc_count::start();
    for (long i = 0; i < calls; ++i) {
      const auto t0 = clk::now();
      f();
      const auto t1 = clk::now();
      v[static_cast<std::size_t>(i)] = std::chrono::duration<double, std::nano>(t1 - t0).count();
    }
    r.allocations = rac_alloc_count::stop();
    r.single = stats_of(v);
    r.batch = r.single;
    std::printf("  %-44s median %10.1f us (p99 %10.1f  max %10.1f)  allocs %ld\n", (group + "/" + name).c_str(),
                r.single.median * 1e-3, r.single.p99 * 1e-3, r.single.max * 1e-3, r.allocations);
    std::fflush(stdout);
    return r;
  }

 private:
  template <typename F>
  void sample(F& f, long nb, long calls, double* batches, double* single) {
    for (long b = 0; b < nb; ++b) {
      const std::uint64_t t0 = ticks();
      for (int k = 0; k < kBatch; ++k) f();
      const std::uint64_t t1 = ticks();
      batches[b] = (static_cast<double>(t1 - t0) - timer_ticks_) * ns_per_tick_ / kBatch;
    }
    for (long i = 0; i < calls; ++i) {
      const std::uint64_t t0 = ticks();
      f();
      const std::uint64_t t1 = ticks();
      single[i] = (static_cast<double>(t1 - t0) - timer_ticks_) * ns_per_tick_;
    }
  }

  static void print(const Result& r) {
    std::printf("  %-44s median %8.1f ns  (single: p99 %8.1f  p99.9 %8.1f  max %9.1f)  allocs %ld%s\n",
                (r.group + "/" + r.name).c_str(), r.batch.median, r.single.p99, r.single.p999, r.single.max,
                r.allocations, r.round_medians.empty() ? "" : "  (interleaved)");
    std::fflush(stdout);
  }

  double ns_per_tick_;
  Stats timer_;
  double timer_ticks_ = 0;
  std::vector<double> single_, batches_;
};

/// Command line shared by the benchmark executables:
///   [--out FILE.json] [--calls N] [--rounds N] [--quick]
/// `exit_code` >= 0 means: stop now with that status (usage printed).
struct Options {
  std::string out;
  long calls = 1 << 20;  ///< timed calls per benchmark
  long loops = 300;      ///< timed runs of the long (closed-loop) benchmarks
  long warmup = 0;       ///< untimed calls first: max(1024, calls / 16)
  int rounds = 16;       ///< rounds of the interleaved pairs (Harness::run_interleaved)
  std::string command;   ///< the command line, for the JSON
  int exit_code = -1;
};

inline Options parse_options(int argc, char** argv) {
  Options o;
  for (int i = 0; i < argc; ++i) o.command += (i ? " " : "") + std::string(argv[i]);
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) {
      o.out = argv[++i];
    } else if (a == "--calls" && i + 1 < argc) {
      o.calls = std::atol(argv[++i]);
    } else if (a == "--rounds" && i + 1 < argc) {
      o.rounds = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--quick") {
      o.calls = 1 << 14;
      o.loops = 5;
      o.rounds = 2;
    } else {
      std::printf("usage: %s [--out FILE.json] [--calls N] [--rounds N] [--quick]\n", argv[0]);
      o.exit_code = a == "--help" ? 0 : 2;
      return o;
    }
  }
  o.warmup = std::max(1L << 10, o.calls / 16);
  return o;
}

}  // namespace rac_bench

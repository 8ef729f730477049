// bench/json_out.hpp: machine description and the JSON report of the C++ benchmarks.
//
// Every report carries a "provenance" object: what was measured (the git commit the
// binary was built from, a dirty flag, the rac version, the headers), how it was built
// (compiler and version, flags, build type) and where and when it ran (CPU model and
// frequency, logical CPUs, the load average and the UTC date when the harness started).
// bench/report.py refuses to put figures into a README table whose commit is not HEAD's
// (unless --allow-stale, which marks them).
#pragma once

#include <cstdio>
#include <ctime>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "harness.hpp"

#ifndef RAC_BENCH_COMPILER
#define RAC_BENCH_COMPILER "unknown"
#endif
#ifndef RAC_BENCH_RAC_VERSION
#define RAC_BENCH_RAC_VERSION "unknown"
#endif
#ifndef RAC_BENCH_BUILD_TYPE
#define RAC_BENCH_BUILD_TYPE "unknown"
#endif
#ifndef RAC_BENCH_HEADERS
#define RAC_BENCH_HEADERS "this tree"
#endif

namespace rac_bench {

// Defined in the file bench/provenance.cmake generates at build time (rac_bench_provenance).
const char* build_commit();
bool build_dirty();

inline std::string json_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (c == '\n') {
      o += "\\n";
      continue;
    }
    o += c;
  }
  return o;
}

/// First "key : value" of /proc/cpuinfo (empty if unavailable).
inline std::string cpuinfo(const std::string& key) {
  std::ifstream f("/proc/cpuinfo");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind(key, 0) == 0) {
      const auto p = line.find(':');
      if (p != std::string::npos) return line.substr(p + 2);
    }
  return "";
}

inline std::string read_first_line(const char* path) {
  std::ifstream f(path);
  std::string line;
  std::getline(f, line);
  return line;
}

/// The compiler as it names itself (__VERSION__), beside CMake's id and version.
inline std::string compiler_banner() {
#if defined(__clang__)
  return "clang " + std::string(__clang_version__);
#elif defined(__GNUC__)
  return "g++ " + std::string(__VERSION__);
#else
  return "unknown";
#endif
}

inline void write_provenance(FILE* f, const std::string& flags) {
  const RunStart& s = run_start();
  std::fprintf(f,
               "  \"provenance\": {\"commit\": \"%s\", \"dirty\": %s, \"rac_version\": \"%s\", \"headers\": \"%s\", "
               "\"compiler\": \"%s\", \"compiler_banner\": \"%s\", \"flags\": \"%s\", \"build_type\": \"%s\", "
               "\"cpu\": \"%s\", \"cpu_mhz\": \"%s\", \"logical_cpus\": %u, \"load_average_start\": \"%s\", "
               "\"date_utc\": \"%s\"},\n",
               build_commit(), build_dirty() ? "true" : "false", json_escape(RAC_BENCH_RAC_VERSION).c_str(),
               json_escape(RAC_BENCH_HEADERS).c_str(), json_escape(RAC_BENCH_COMPILER).c_str(),
               json_escape(compiler_banner()).c_str(), json_escape(flags).c_str(),
               json_escape(RAC_BENCH_BUILD_TYPE).c_str(), json_escape(cpuinfo("model name")).c_str(),
               json_escape(cpuinfo("cpu MHz")).c_str(), std::thread::hardware_concurrency(),
               json_escape(s.load_average).c_str(), s.date_utc.c_str());
}

inline void write_stats(FILE* f, const char* key, const Stats& s) {
  std::fprintf(f,
               "\"%s\": {\"min\": %.3f, \"median\": %.3f, \"p99\": %.3f, \"p99_9\": %.3f, \"max\": %.3f, "
               "\"mean\": %.3f, \"samples\": %zu}",
               key, s.min, s.median, s.p99, s.p999, s.max, s.mean, s.samples);
}

inline bool write_json(const std::string& path, const std::string& flags, const std::string& variant,
                       const Harness& h, const std::vector<Result>& rs, const std::string& command) {
  FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return false;
  std::fprintf(f, "{\n  \"benchmark\": \"rac C++ latency\",\n  \"variant\": \"%s\",\n", json_escape(variant).c_str());
  std::fprintf(f, "  \"command\": \"%s\",\n", json_escape(command).c_str());
  write_provenance(f, flags);
  std::fprintf(f, "  \"machine\": {\"cpu\": \"%s\", \"logical_cpus\": %u, \"cpu_mhz\": \"%s\", \"clocksource\": \"%s\"},\n",
               json_escape(cpuinfo("model name")).c_str(), std::thread::hardware_concurrency(),
               cpuinfo("cpu MHz").c_str(),
               read_first_line("/sys/devices/system/clocksource/clocksource0/current_clocksource").c_str());
  std::fprintf(f, "  \"compiler\": \"%s\",\n  \"flags\": \"%s\",\n", json_escape(compiler_banner()).c_str(),
               json_escape(flags).c_str());
  std::fprintf(f, "  \"timer\": {\"name\": \"%s\", \"ns_per_tick\": %.6f, ", timer_name(), h.ns_per_tick());
  write_stats(f, "cost_ns", h.timer_cost_ns());
  std::fprintf(f, "},\n");
  std::fprintf(f,
               "  \"method\": {\"batch\": \"per-call ns = (time of %d back-to-back calls - timer cost) / %d; "
               "quote batch.median\", \"single\": \"each call timed alone, timer cost (median) subtracted; "
               "tail figures p99, p99_9, max\", \"long\": \"calls >= 10 us (closed loops) timed one by one with "
               "steady_clock; batch == single\", \"units\": \"ns\", \"allocations\": \"malloc-family calls counted "
               "during both timed loops (-1: not counted)\", \"inputs\": \"1024 measurements and references "
               "sampled from a 10 s closed loop of the paper scenario, cycled; each output is fed back into the "
               "next input (x + 0.0 * output) so calls cannot be elided or overlapped\"},\n",
               Harness::kBatch, Harness::kBatch);
  std::fprintf(f, "  \"results\": [\n");
  for (std::size_t i = 0; i < rs.size(); ++i) {
    const Result& r = rs[i];
    std::fprintf(f, "    {\"group\": \"%s\", \"name\": \"%s\", \"calls\": %ld, \"batch_size\": %d, \"allocations\": %ld, ",
                 json_escape(r.group).c_str(), json_escape(r.name).c_str(), r.calls, r.batch_size, r.allocations);
    if (!r.note.empty()) std::fprintf(f, "\"note\": \"%s\", ", json_escape(r.note).c_str());
    write_stats(f, "batch", r.batch);
    std::fprintf(f, ", ");
    write_stats(f, "single", r.single);
    if (!r.round_medians.empty()) {  // interleaved (Harness::run_interleaved): batch median of each round
      std::fprintf(f, ", \"interleaved\": \"%s\", \"round_medians\": [", json_escape(r.interleaved_with).c_str());
      for (std::size_t k = 0; k < r.round_medians.size(); ++k)
        std::fprintf(f, "%s%.3f", k ? ", " : "", r.round_medians[k]);
      std::fprintf(f, "]");
    }
    std::fprintf(f, "}%s\n", i + 1 < rs.size() ? "," : "");
  }
  std::fprintf(f, "  ]\n}\n");
  std::fclose(f);
  return true;
}

}  // namespace rac_bench

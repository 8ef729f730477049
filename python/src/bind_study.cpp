// Bindings for the comparison/robustness study (rac.study) on the paper's arm. Registered
// from bindings.cpp through bind_study(m), after Scenario and SensorModel exist.
//   XFilterKind, XFilterConfig, SensorModel.x_filter   (rac/filters.hpp)
//   study_run_metrics(scenarios, threads, ...)        (rac/study.hpp)
// The study on the chain task scenarios (study_task_run_metrics, study_task_simulate) is
// python/src/task_study.hpp, registered by bind_task.cpp beside the loops it runs.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "rac/filters.hpp"
#include "rac/study.hpp"
#include "support.hpp"

namespace py = pybind11;

using namespace rac;

void bind_study(py::module_& m) {
  py::enum_<XFilterKind>(m, "XFilterKind", "Filter stage on the measured X (rac/filters.hpp).")
      .value("none", XFilterKind::none)
      .value("low_pass", XFilterKind::low_pass, "first-order low-pass, time constant T")
      .value("alpha_beta", XFilterKind::alpha_beta, "alpha-beta tracker (gains alpha, beta)")
      .value("complementary", XFilterKind::complementary, "FK(lengths, q) + low-pass of X - FK(lengths, q)")
      .value("complementary_ab", XFilterKind::complementary_ab, "FK(lengths, q) + alpha-beta track of X - FK(lengths, q)");

  py::class_<XFilterConfig> xf(m, "XFilterConfig",
                               "Filter between the task-space sensor and the controller; validated by Scenario.validate().");
  xf.def(py::init([](py::kwargs kw) {
       XFilterConfig c;
       py::object o = py::cast(c);
       for (auto item : kw) {
         const std::string key = item.first.cast<std::string>();
         if (!py::hasattr(o, key.c_str()) || key.rfind("_", 0) == 0)
           throw py::value_error("XFilterConfig has no field '" + key + "'");
         o.attr(key.c_str()) = item.second;
       }
       XFilterConfig r = o.cast<XFilterConfig>();
       r.validate();
       return r;
     }),
     "XFilterConfig(**fields): kind, time_constant [s], alpha, beta, lengths [m], pass_x_dot.")
      .def_property("kind", RAC_FIELD(XFilterConfig, kind), "none, low_pass, alpha_beta, complementary, complementary_ab")
      .def_property("time_constant", RAC_FIELD(XFilterConfig, time_constant), "[s]")
      .def_property("alpha", RAC_FIELD(XFilterConfig, alpha))
      .def_property("beta", RAC_FIELD(XFilterConfig, beta))
      .def_property("pass_x_dot", RAC_FIELD(XFilterConfig, pass_x_dot))
      .def_property("lengths", RAC_FIELD(XFilterConfig, lengths), "[m]")
      .def("validate", [](const XFilterConfig& c) { c.validate(); })
      .def("copy", [](const XFilterConfig& c) { return c; });

  // SensorModel is registered by bindings.cpp; add the field that lives in filters.hpp.
  auto sm = py::reinterpret_borrow<py::class_<SensorModel>>(m.attr("SensorModel"));
  sm.def_property("x_filter", RAC_FIELD(SensorModel, x_filter), "filter stage on X (XFilterConfig)");

  m.def(
      "study_run_metrics",
      [](const py::handle& scenarios, const py::handle& threads_, const py::handle& threshold_mm,
         const py::handle& after_s, const py::handle& chatter_from_s, const py::object& progress) {
        const std::vector<Scenario> scs = racpy::to_objects<Scenario>(scenarios, "scenarios");
        const int threads = static_cast<int>(racpy::to_integer(threads_, "threads", 1, 4096));
        const MetricsOptions o{racpy::to_real(threshold_mm, "threshold_mm"), racpy::to_real(after_s, "after_s"),
                               racpy::to_real(chatter_from_s, "chatter_from_s")};
        if (!progress.is_none() && !PyCallable_Check(progress.ptr()))
          racpy::raise(PyExc_TypeError, "progress must be callable or None; got " + racpy::describe(progress));
        const std::size_t n = scs.size();
        for (std::size_t i = 0; i < n; ++i) {  // ValueError before any work, naming the run
          try {
            scs[i].validate();
          } catch (const std::invalid_argument& e) {
            throw py::value_error("study_run_metrics: run " + std::to_string(i) + " of " + std::to_string(n) + ": " +
                                  e.what());
          }
        }
        std::vector<RunMetrics> out;
        racpy::watch([&](std::atomic<bool>& stop,
                         std::atomic<std::size_t>& done) { run_metrics_batch(scs, o, threads, out, &done, &stop); },
                     n, progress, "study_run_metrics:");
        py::dict d;
        d["success"] = racpy::column<bool>(out, [](const RunMetrics& r) { return r.success; });
        d["settle_time_s"] = racpy::column<double>(out, [](const RunMetrics& r) { return r.settle_time_s; });
        d["max_error_x_mm"] = racpy::column<double>(out, [](const RunMetrics& r) { return r.max_error_mm[0]; });
        d["max_error_y_mm"] = racpy::column<double>(out, [](const RunMetrics& r) { return r.max_error_mm[1]; });
        d["rms_error_x_mm"] = racpy::column<double>(out, [](const RunMetrics& r) { return r.rms_error_mm[0]; });
        d["rms_error_y_mm"] = racpy::column<double>(out, [](const RunMetrics& r) { return r.rms_error_mm[1]; });
        d["peak_tau_1_Nm"] = racpy::column<double>(out, [](const RunMetrics& r) { return r.peak_tau_Nm[0]; });
        d["peak_tau_2_Nm"] = racpy::column<double>(out, [](const RunMetrics& r) { return r.peak_tau_Nm[1]; });
        d["chattering_1_Nm"] = racpy::column<double>(out, [](const RunMetrics& r) { return r.chattering_Nm[0]; });
        d["chattering_2_Nm"] = racpy::column<double>(out, [](const RunMetrics& r) { return r.chattering_Nm[1]; });
        d["diverged"] = racpy::column<bool>(out, [](const RunMetrics& r) { return r.diverged; });
        d["divergence_time_s"] = racpy::column<double>(out, [](const RunMetrics& r) { return r.divergence_time_s; });
        d["fault_samples"] = racpy::column<std::int64_t>(out, [](const RunMetrics& r) { return r.fault_samples; });
        d["status_union"] = racpy::column<std::uint32_t>(out, [](const RunMetrics& r) { return r.status_union; });
        d["duration_s"] = racpy::column<double>(out, [](const RunMetrics& r) { return r.duration_s; });
        return d;
      },
      py::arg("scenarios"), py::arg("threads") = 2, py::arg("threshold_mm") = 1.0, py::arg("after_s") = 1.0,
      py::arg("chatter_from_s") = 0.1, py::arg("progress") = py::none(),
      "Run scenarios on a std::thread pool (GIL released) keeping only their metrics (rac/study.hpp); "
      "returns a dict of numpy columns, one entry per scenario. progress(n) is called with the number of "
      "newly finished runs.");

}

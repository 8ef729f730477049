// Bindings for the comparison/robustness study (rac.study). Registered from
// bindings.cpp through bind_study(m), after Scenario and SensorModel exist.
//   XFilterKind, XFilterConfig, SensorModel.x_filter   (rac/filters.hpp)
//   study_run_metrics(scenarios, threads, ...)        (rac/study.hpp)
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <exception>
#include <string>
#include <thread>
#include <vector>

#include "rac/filters.hpp"
#include "rac/study.hpp"

namespace py = pybind11;
using namespace rac;

namespace {

Vec2 vec2(const py::handle& obj, const char* name) {
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a) throw py::value_error(std::string(name) + " must be a float array of shape (2,) or a scalar");
  if (a.ndim() == 0) return Vec2::Constant(*a.data());
  if (a.ndim() != 1 || a.shape(0) != 2) throw py::value_error(std::string(name) + " must have shape (2,) or be a scalar");
  return Vec2(a.data()[0], a.data()[1]);
}

py::array ro2(const Vec2& v) {
  py::array_t<double> a(2);
  std::memcpy(a.mutable_data(), v.data(), 2 * sizeof(double));
  a.attr("flags").attr("writeable") = false;
  return a;
}

template <typename T>
py::array column(const std::vector<RunMetrics>& r, T (*get)(const RunMetrics&)) {
  py::array_t<T> a(static_cast<py::ssize_t>(r.size()));
  T* p = a.mutable_data();
  for (std::size_t i = 0; i < r.size(); ++i) p[i] = get(r[i]);
  return a;
}

}  // namespace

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
      .def_property(
          "kind", [](const XFilterConfig& c) { return c.kind; },
          [](XFilterConfig& c, py::object v) {
            if (py::isinstance<py::str>(v)) {
              const std::string s = v.cast<std::string>();
              if (s == "none") c.kind = XFilterKind::none;
              else if (s == "low_pass") c.kind = XFilterKind::low_pass;
              else if (s == "alpha_beta") c.kind = XFilterKind::alpha_beta;
              else if (s == "complementary") c.kind = XFilterKind::complementary;
              else if (s == "complementary_ab") c.kind = XFilterKind::complementary_ab;
              else
                throw py::value_error("XFilterConfig.kind must be one of none, low_pass, alpha_beta, complementary, complementary_ab (got '" +
                                      s + "')");
            } else {
              c.kind = v.cast<XFilterKind>();
            }
          })
      .def_readwrite("time_constant", &XFilterConfig::time_constant, "[s]")
      .def_readwrite("alpha", &XFilterConfig::alpha)
      .def_readwrite("beta", &XFilterConfig::beta)
      .def_readwrite("pass_x_dot", &XFilterConfig::pass_x_dot)
      .def_property(
          "lengths", [](const XFilterConfig& c) { return ro2(c.lengths); },
          [](XFilterConfig& c, py::object v) { c.lengths = vec2(v, "XFilterConfig.lengths"); }, "[m]")
      .def("validate", [](const XFilterConfig& c) { c.validate(); })
      .def("copy", [](const XFilterConfig& c) { return c; });

  // SensorModel is registered by bindings.cpp; add the field that lives in filters.hpp.
  auto sm = py::reinterpret_borrow<py::class_<SensorModel>>(m.attr("SensorModel"));
  sm.def_readwrite("x_filter", &SensorModel::x_filter, "filter stage on X (XFilterConfig)");

  m.def(
      "study_run_metrics",
      [](const std::vector<Scenario>& scs, int threads, double threshold_mm, double after_s, double chatter_from_s,
         std::function<void(std::size_t)> progress) {
        for (const auto& s : scs) s.validate();  // ValueError before any work
        MetricsOptions o{threshold_mm, after_s, chatter_from_s};
        std::vector<RunMetrics> out;
        {
          py::gil_scoped_release release;
          std::atomic<std::size_t> done{0};
          std::exception_ptr err;
          std::thread runner([&] {
            try {
              run_metrics_batch(scs, o, threads, out, &done);
            } catch (...) {
              err = std::current_exception();
            }
            done.store(scs.size() + 1);  // sentinel: finished
          });
          std::size_t reported = 0;
          while (progress) {
            const std::size_t d = done.load();
            const bool finished = d > scs.size();
            const std::size_t now = finished ? scs.size() : d;
            if (now != reported) {
              py::gil_scoped_acquire acquire;
              progress(now - reported);
              reported = now;
            }
            if (finished) break;
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
          }
          runner.join();
          if (err) std::rethrow_exception(err);
        }
        py::dict d;
        d["success"] = column<bool>(out, [](const RunMetrics& r) { return r.success; });
        d["settle_time_s"] = column<double>(out, [](const RunMetrics& r) { return r.settle_time_s; });
        d["max_error_x_mm"] = column<double>(out, [](const RunMetrics& r) { return r.max_error_mm[0]; });
        d["max_error_y_mm"] = column<double>(out, [](const RunMetrics& r) { return r.max_error_mm[1]; });
        d["rms_error_x_mm"] = column<double>(out, [](const RunMetrics& r) { return r.rms_error_mm[0]; });
        d["rms_error_y_mm"] = column<double>(out, [](const RunMetrics& r) { return r.rms_error_mm[1]; });
        d["peak_tau_1_Nm"] = column<double>(out, [](const RunMetrics& r) { return r.peak_tau_Nm[0]; });
        d["peak_tau_2_Nm"] = column<double>(out, [](const RunMetrics& r) { return r.peak_tau_Nm[1]; });
        d["chattering_1_Nm"] = column<double>(out, [](const RunMetrics& r) { return r.chattering_Nm[0]; });
        d["chattering_2_Nm"] = column<double>(out, [](const RunMetrics& r) { return r.chattering_Nm[1]; });
        d["diverged"] = column<bool>(out, [](const RunMetrics& r) { return r.diverged; });
        d["divergence_time_s"] = column<double>(out, [](const RunMetrics& r) { return r.divergence_time_s; });
        d["fault_samples"] = column<std::int64_t>(out, [](const RunMetrics& r) { return r.fault_samples; });
        d["status_union"] = column<std::uint32_t>(out, [](const RunMetrics& r) { return r.status_union; });
        d["duration_s"] = column<double>(out, [](const RunMetrics& r) { return r.duration_s; });
        return d;
      },
      py::arg("scenarios"), py::arg("threads") = 2, py::arg("threshold_mm") = 1.0, py::arg("after_s") = 1.0,
      py::arg("chatter_from_s") = 0.1, py::arg("progress") = nullptr,
      "Run scenarios on a std::thread pool (GIL released) keeping only their metrics (rac/study.hpp); "
      "returns a dict of numpy columns, one entry per scenario. progress(n) is called with the number of "
      "newly finished runs.");
}

// Python bindings of rac (module rac._core). Thin: every equation lives in
// cpp/include/rac/; here only conversion, validation messages and the GIL.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/eigen.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <optional>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "rac/rac.hpp"
#include "support.hpp"

namespace py = pybind11;
using namespace rac;
using racpy::f64_array;
using racpy::ro_copy;
using racpy::to_enum;
using racpy::to_real;
using racpy::to_vec;

void bind_study(py::module_& m);  // bind_study.cpp
void bind_chain(py::module_& m);  // bind_chain.cpp
void bind_task(py::module_& m);   // bind_task.cpp

namespace {

// New numpy arrays from small Eigen objects (row-major), cheaper than the Eigen caster's
// capsule-owned copy.
template <int N>
inline py::array_t<double> out_vec(const Eigen::Matrix<double, N, 1>& v) {
  py::array_t<double> a(N);
  std::memcpy(a.mutable_data(), v.data(), sizeof(double) * N);
  return a;
}
template <int R, int C>
inline py::array_t<double> out_mat(const Eigen::Matrix<double, R, C>& m) {
  py::array_t<double> a({R, C});
  double* d = a.mutable_data();
  for (int i = 0; i < R; ++i)
    for (int j = 0; j < C; ++j) d[i * C + j] = m(i, j);
  return a;
}

Mat5 to_gamma(const py::handle& obj) {
  const auto a = racpy::real_array(obj, "ControllerConfig.Gamma", "a scalar, a (5,) diagonal or a (5, 5) matrix");
  Mat5 G = Mat5::Zero();
  if (a.ndim() == 0) {
    G.diagonal().setConstant(*a.data());
  } else if (a.ndim() == 1 && a.shape(0) == 5) {
    for (int i = 0; i < 5; ++i) G(i, i) = a.data()[i];
  } else if (a.ndim() == 2 && a.shape(0) == 5 && a.shape(1) == 5) {
    for (int i = 0; i < 5; ++i)
      for (int j = 0; j < 5; ++j) G(i, j) = a.data()[i * 5 + j];
  } else {
    throw py::value_error("ControllerConfig.Gamma must be a scalar, a diagonal of shape (5,) or a (5, 5) matrix");
  }
  return G;
}

// Apply keyword arguments as attribute assignments; unknown names are a ValueError.
void apply_kwargs(py::object self, const py::kwargs& kw, const char* cls) {
  for (auto item : kw) {
    const std::string key = item.first.cast<std::string>();
    if (!py::hasattr(self, key.c_str()) || key.rfind("_", 0) == 0)
      throw py::value_error(std::string(cls) + " has no field '" + key + "'");
    self.attr(key.c_str()) = item.second;
  }
}

// A vector field of N entries (N is the field's own size; kept for the reader).
#define RAC_VEC_PROP(cls, Struct, N, field, doc) cls.def_property(#field, RAC_FIELD(Struct, field), doc)

// step()'s arguments: six (2,) arrays and an optional measured X_dot (None if absent).
void read_step_args(Measurement& mm, Reference& r, py::handle q, py::handle qd, py::handle X, py::handle Xd,
                    py::handle Xd_dot, py::handle Xd_ddot, py::handle X_dot) {
  mm.q = to_vec<2>(q, "q", false);
  mm.qd = to_vec<2>(qd, "qd", false);
  mm.X = to_vec<2>(X, "X", false);
  if (!X_dot.is_none()) {
    mm.X_dot = to_vec<2>(X_dot, "X_dot", false);
    mm.has_X_dot = true;
  }
  r.Xd = to_vec<2>(Xd, "Xd", false);
  r.Xd_dot = to_vec<2>(Xd_dot, "Xd_dot", false);
  r.Xd_ddot = to_vec<2>(Xd_ddot, "Xd_ddot", false);
}

// Recycled log storage. The arrays of one simulate() result share one owner (the
// SimulationLog, held by a capsule); when the last of them dies, the log's vectors come
// back here, so that the next simulate() writes into memory that is already mapped
// instead of faulting in fresh pages: on a VM that is about 1.5 ms of a 10 s run's 4 ms
// (bench/README.md). Bounded in count and bytes; logs too big to keep are freed.
class LogPool {
 public:
  static constexpr std::size_t kMaxLogs = 32;
  static constexpr std::size_t kMaxBytes = std::size_t{64} << 20;

  static LogPool& get() {
    static LogPool* pool = new LogPool();  // never destroyed: capsules may die at interpreter exit
    return *pool;
  }
  /// The smallest pooled log with room for `rows` rows, else an empty one.
  SimulationLog take(std::size_t rows) {
    std::lock_guard<std::mutex> lock(mu_);
    std::size_t best = free_.size();
    for (std::size_t i = 0; i < free_.size(); ++i)
      if (free_[i].t.capacity() >= rows && (best == free_.size() || free_[i].t.capacity() < free_[best].t.capacity()))
        best = i;
    if (best == free_.size()) return SimulationLog{};
    SimulationLog L = std::move(free_[best]);
    free_.erase(free_.begin() + static_cast<std::ptrdiff_t>(best));
    bytes_ -= L.capacity_bytes();
    return L;
  }
  void give(SimulationLog&& L) {
    const std::size_t b = L.capacity_bytes();
    std::lock_guard<std::mutex> lock(mu_);
    if (b == 0 || b > kMaxBytes) return;  // L frees its memory on return
    while (!free_.empty() && (free_.size() >= kMaxLogs || bytes_ + b > kMaxBytes)) {
      bytes_ -= free_.front().capacity_bytes();
      free_.erase(free_.begin());  // oldest first
    }
    bytes_ += b;
    free_.push_back(std::move(L));
  }
  std::pair<std::size_t, std::size_t> info() {
    std::lock_guard<std::mutex> lock(mu_);
    return {free_.size(), bytes_};
  }
  void clear() {
    std::lock_guard<std::mutex> lock(mu_);
    free_.clear();
    bytes_ = 0;
  }

 private:
  std::mutex mu_;
  std::vector<SimulationLog> free_;
  std::size_t bytes_ = 0;
};

template <typename T>
py::array view(const std::vector<T>& v, std::vector<py::ssize_t> shape, const py::capsule& owner) {
  return py::array_t<T>(shape, v.data(), owner);
}

py::dict log_to_dict(SimulationLog&& L) {
  const auto n = static_cast<py::ssize_t>(L.n);
  L.shrink(L.n);  // sizes only; the capacity stays for recycling
  auto* heap = new SimulationLog(std::move(L));
  py::capsule owner(heap, [](void* p) {
    auto* log = static_cast<SimulationLog*>(p);
    LogPool::get().give(std::move(*log));
    delete log;
  });
  const SimulationLog& H = *heap;
  py::dict d;
  d["t"] = view(H.t, {n}, owner);
  d["q"] = view(H.q, {n, 2}, owner);
  d["qd"] = view(H.qd, {n, 2}, owner);
  d["X"] = view(H.X, {n, 2}, owner);
  d["Xd"] = view(H.Xd, {n, 2}, owner);
  d["e"] = view(H.e, {n, 2}, owner);
  d["tau"] = view(H.tau, {n, 2}, owner);
  d["P_hat"] = view(H.P_hat, {n, 5}, owner);
  d["V"] = view(H.V, {n}, owner);
  d["status"] = view(H.status, {n}, owner);
  d["diverged"] = H.diverged;
  d["divergence_time"] = H.divergence_time;
  d["divergence_reason"] = std::string(H.diverged ? divergence_name(H.reason) : "");
  d["status_union"] = H.status_union;
  d["dt"] = H.dt;
  return d;
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "rac._core: C++ core of rac (robust adaptive task-space control, Soltanpour & Shafiei 2010)";

  // ---- enums --------------------------------------------------------------------------
  py::enum_<Law>(m, "Law", "Control law run by Controller.step().")
      .value("proposed", Law::proposed, "eq. (38): nominal + K Z_q + J^T e + adaptive u_a + robust u_r")
      .value("computed_torque", Law::computed_torque, "nominal model + K Z_q + J^T e, no adaptation or robust term")
      .value("adaptive", Law::adaptive, "Slotine-Li adaptive, eq. (38) without u_r")
      .value("robust", Law::robust, "sliding mode, eq. (38) without u_a")
      .value("pd_gravity", Law::pd_gravity, "task-space PD J^T (Kp e + Kd edot) + G_k(q)");
  py::enum_<RegressorForm>(m, "RegressorForm", "Regressor of the adaptive term.")
      .value("slotine_li", RegressorForm::slotine_li, "Ysl(q, qd, qd_p, qdd_p): sound, default")
      .value("acceleration", RegressorForm::acceleration, "printed Y(q, qd, qdd_hat): unstable");
  py::enum_<RhoMode>(m, "RhoMode", "Robust gain rho.")
      .value("constant", RhoMode::constant)
      .value("bound", RhoMode::bound, "eq. (33): xi_f0 + xi_f1 |qd| + xi_t");
  py::enum_<RobustMode>(m, "RobustMode", "Robust term shape.")
      .value("discontinuous", RobustMode::discontinuous, "eq. (36)")
      .value("boundary_layer", RobustMode::boundary_layer, "rho Z / max(|Z|, eps)");
  py::enum_<CoulombModel>(m, "CoulombModel").value("sign", CoulombModel::sign).value("tanh", CoulombModel::tanh);
  py::enum_<PathKind>(m, "PathKind")
      .value("circle", PathKind::circle)
      .value("lissajous", PathKind::lissajous)
      .value("point_to_point", PathKind::point_to_point)
      .value("circle_multisine", PathKind::circle_multisine, "circle plus a multi-sine (Path.exciting())");
  py::enum_<Estimator>(m, "Estimator", "Adaptive law updating P_hat (docs/adaptation.md).")
      .value("gradient", Estimator::gradient, "P_hat' = Gamma W^T Z_q: the paper's law")
      .value("composite", Estimator::composite, "Slotine-Li 1989: tracking plus filtered-torque prediction error");
  py::enum_<adaptation::GainUpdate>(m, "GainUpdate", "Gain of the composite law.")
      .value("constant", adaptation::GainUpdate::constant)
      .value("bounded_forgetting", adaptation::GainUpdate::bounded_forgetting,
             "least-squares gain with bounded-gain forgetting");
  py::enum_<adaptation::Leakage>(m, "Leakage", "Leakage (robust modification) of the adaptive law.")
      .value("none", adaptation::Leakage::none)
      .value("sigma", adaptation::Leakage::sigma, "- sigma (P_hat - P_hat0)")
      .value("e_modification", adaptation::Leakage::e_modification, "- sigma |Z_q| (P_hat - P_hat0)");

  // status bits
  py::module_ st = m.def_submodule("status", "Bits of the status word (0 = nominal).");
  st.attr("OK") = status::kOk;
  st.attr("SINGULAR") = status::kSingular;
  st.attr("SATURATED") = status::kSaturated;
  st.attr("PROJECTED") = status::kProjected;
  st.attr("FAULT_NONFINITE") = status::kFaultNonFinite;
  st.attr("FAULT_RANGE") = status::kFaultRange;
  st.attr("FAULT_NUMERICAL") = status::kFaultNumerical;
  st.attr("FAULT_MASK") = status::kFaultMask;
  st.attr("SAFE_GRAVITY") = status::kSafeGravity;
  st.attr("SAFE_HOLD") = status::kSafeHold;
  st.attr("SAFE_DAMPED") = status::kSafeDamped;
  st.attr("SAFE_ZERO") = status::kSafeZero;
  py::enum_<FaultPolicy>(m, "FaultPolicy", "Safe torque of a faulted step (rac/fault_policy.hpp, docs/faults.md).")
      .value("nominal_gravity", FaultPolicy::nominal_gravity, "G(theta_k, q): the nominal model only")
      .value("gravity", FaultPolicy::gravity, "G(theta_k + P_hat, q) - D qd (default)")
      .value("hold", FaultPolicy::hold, "the last good torque for fault_hold_time, then as gravity");

  // ---- arm parameters ---------------------------------------------------------------
  py::class_<ArmParameters> arm(m, "ArmParameters",
                                "Two-link elbow arm: lengths l1, l2 [m], point masses m1, m2 [kg], gravity g [m/s^2].");
  arm.def(py::init([](py::kwargs kw) {
            auto o = py::cast(ArmParameters{});
            apply_kwargs(o, kw, "ArmParameters");
            o.cast<ArmParameters&>().validate();
            return o.cast<ArmParameters>();
          }),
          "ArmParameters(**fields): defaults are Table 1 (1, 1, 1, 1, 9.8); validated.")
      .def_property("l1", RAC_FIELD(ArmParameters, l1))
      .def_property("l2", RAC_FIELD(ArmParameters, l2))
      .def_property("m1", RAC_FIELD(ArmParameters, m1))
      .def_property("m2", RAC_FIELD(ArmParameters, m2))
      .def_property("g", RAC_FIELD(ArmParameters, g))
      .def("validate", [](const ArmParameters& a) { a.validate(); }, "Raise ValueError naming a bad field.")
      .def("theta", [](const ArmParameters& a) { return ro_copy(theta(a)); }, "Base parameters of eq. (45), shape (5,).")
      .def("__repr__", [](const ArmParameters& a) {
        return "ArmParameters(l1=" + std::to_string(a.l1) + ", l2=" + std::to_string(a.l2) + ", m1=" +
               std::to_string(a.m1) + ", m2=" + std::to_string(a.m2) + ", g=" + std::to_string(a.g) + ")";
      });
  m.def("table1_arm", &table1_arm, "Table 1: the simulated arm.");
  m.def("table2_known_arm", &table2_known_arm, "Table 2: the controller's nominal model.");
  m.def("theta", [](const py::handle& a) { return ro_copy(theta(racpy::to_object<ArmParameters>(a, "arm"))); }, py::arg("arm"),
        "eq. (45): theta = [l2^2 m2, l1 l2 m2, l1^2 (m1+m2), m2 l2 g, (m1+m2) l1 g].");

  // ---- model functions (numpy in, numpy out) -------------------------------------------
  auto th_ = [](py::object o) { return to_vec<5>(o, "theta", false); };
  auto v2 = [](py::object o, const char* n) { return to_vec<2>(o, n, false); };
  m.def("mass_matrix", [=](py::object th, py::object q) { return out_mat(Mat2(mass_matrix(th_(th), trig(v2(q, "q"))))); },
        py::arg("theta"), py::arg("q"), "M(q) of eqs. (40)-(42), corrected; shape (2, 2) [kg m^2].");
  m.def("coriolis_matrix",
        [=](py::object th, py::object q, py::object qd) {
          return out_mat(Mat2(coriolis_matrix(th_(th), trig(v2(q, "q")), v2(qd, "qd"))));
        },
        py::arg("theta"), py::arg("q"), py::arg("qd"), "Christoffel C(q, qd); shape (2, 2).");
  m.def("gravity", [=](py::object th, py::object q) { return out_vec(Vec2(gravity(th_(th), trig(v2(q, "q"))))); },
        py::arg("theta"), py::arg("q"), "G(q); shape (2,) [N m].");
  m.def("regressor",
        [=](py::object q, py::object qd, py::object qdd) {
          return out_mat(Mat25(regressor(trig(v2(q, "q")), v2(qd, "qd"), v2(qdd, "qdd"))));
        },
        py::arg("q"), py::arg("qd"), py::arg("qdd"), "Table 3 corrected: Y theta = M qdd + C qd + G; shape (2, 5).");
  m.def("regressor_slotine_li",
        [=](py::object q, py::object qd, py::object v, py::object a) {
          return out_mat(Mat25(regressor_slotine_li(trig(v2(q, "q")), v2(qd, "qd"), v2(v, "v"), v2(a, "a"))));
        },
        py::arg("q"), py::arg("qd"), py::arg("v"), py::arg("a"), "Ysl theta = M a + C(q, qd) v + G; shape (2, 5).");
  m.def("forward_kinematics", [=](py::handle l1, py::handle l2, py::object q) {
          return out_vec(Vec2(forward_kinematics(to_real(l1, "l1"), to_real(l2, "l2"), v2(q, "q"))));
        },
        py::arg("l1"), py::arg("l2"), py::arg("q"), "eq. (47): X(q); shape (2,) [m].");
  m.def("jacobian", [=](py::handle l1, py::handle l2, py::object q) {
          return out_mat(Mat2(jacobian(to_real(l1, "l1"), to_real(l2, "l2"), v2(q, "q"))));
        },
        py::arg("l1"), py::arg("l2"), py::arg("q"), "eq. (46): J(q); shape (2, 2).");
  m.def("jacobian_dot",
        [=](py::handle l1, py::handle l2, py::object q, py::object qd) {
          return out_mat(Mat2(jacobian_dot(to_real(l1, "l1"), to_real(l2, "l2"), trig(v2(q, "q")), v2(qd, "qd"))));
        },
        py::arg("l1"), py::arg("l2"), py::arg("q"), py::arg("qd"), "dJ/dt along qd; shape (2, 2).");
  m.def("inverse_kinematics",
        [=](py::handle l1, py::handle l2, py::object X, py::handle elbow_up) -> py::object {
          Vec2 q;
          if (!inverse_kinematics(to_real(l1, "l1"), to_real(l2, "l2"), v2(X, "X"), q, racpy::to_bool(elbow_up, "elbow_up")))
            return py::none();
          return py::cast(q);
        },
        py::arg("l1"), py::arg("l2"), py::arg("X"), py::arg("elbow_up") = true,
        "Joint angles reaching X (q2 > 0 when elbow_up), or None when out of reach.");

  // ---- unstructured terms ----------------------------------------------------------------
  py::class_<Disturbance> dist(m, "Disturbance",
                               "T_d(t) = constant + step_amplitude [t >= step_time] + sin_amplitude sin(sin_omega t + sin_phase) [N m].");
  dist.def(py::init([](py::kwargs kw) {
    auto o = py::cast(Disturbance{});
    apply_kwargs(o, kw, "Disturbance");
    return o.cast<Disturbance>();
  }));
  RAC_VEC_PROP(dist, Disturbance, 2, constant, "constant torque per joint [N m]");
  RAC_VEC_PROP(dist, Disturbance, 2, step_amplitude, "step added at step_time [N m]");
  RAC_VEC_PROP(dist, Disturbance, 2, sin_amplitude, "sinusoid amplitude [N m]");
  dist.def_property("step_time", RAC_FIELD(Disturbance, step_time))
      .def_property("sin_omega", RAC_FIELD(Disturbance, sin_omega))
      .def_property("sin_phase", RAC_FIELD(Disturbance, sin_phase))
      .def("__call__", [](const Disturbance& d, py::handle t) { return Vec2(d(to_real(t, "t"))); }, py::arg("t"));

  py::class_<UnstructuredTerms> ut(m, "UnstructuredTerms",
                                   "Friction and disturbance dA = F_d qd + F_s(qd) + T_d(t) (eqs. 1, 23); defaults Table 1.");
  ut.def(py::init([](py::kwargs kw) {
       auto o = py::cast(UnstructuredTerms{});
       apply_kwargs(o, kw, "UnstructuredTerms");
       o.cast<UnstructuredTerms&>().validate();
       return o.cast<UnstructuredTerms>();
     }))
      .def_static("none", &UnstructuredTerms::none, "No friction, no disturbance.");
  RAC_VEC_PROP(ut, UnstructuredTerms, 2, F_d, "viscous coefficient per joint [N m s/rad]");
  RAC_VEC_PROP(ut, UnstructuredTerms, 2, F_s, "Coulomb level per joint [N m]");
  ut.def_property("coulomb", [](const UnstructuredTerms& u) { return u.coulomb; },
                  [](UnstructuredTerms& u, py::object v) { u.coulomb = to_enum<CoulombModel>(v, "UnstructuredTerms.coulomb"); })
      .def_property("coulomb_eps", RAC_FIELD(UnstructuredTerms, coulomb_eps))
      .def_property("T_d", RAC_FIELD(UnstructuredTerms, T_d))
      .def("validate", [](const UnstructuredTerms& u) { u.validate(); })
      .def("__call__", [](const UnstructuredTerms& u, py::handle t, py::object qd) { return Vec2(u(to_real(t, "t"), to_vec<2>(qd, "qd", false))); },
           py::arg("t"), py::arg("qd"), "dA(t, qd) [N m].");

  // ---- path -------------------------------------------------------------------------------
  py::class_<Path> path(m, "Path", "Desired task-space path with analytic Xd, Xd_dot, Xd_ddot.");
  path.def(py::init([](py::kwargs kw) {
        auto o = py::cast(Path{});
        apply_kwargs(o, kw, "Path");
        o.cast<Path&>().validate();
        return o.cast<Path>();
      }))
      .def_static("circle",
                  [](py::handle c, py::handle r, py::handle w, py::handle ph) {
                    return Path::circle(to_vec<2>(c, "centre", false), to_real(r, "radius"), to_real(w, "omega"),
                                        to_real(ph, "phase"));
                  },
                  py::arg("centre"), py::arg("radius"), py::arg("omega"), py::arg("phase") = 0.0,
                  "Circle: Xd = centre + radius [cos(omega t + phase), sin(omega t + phase)].")
      .def_static("lissajous",
                  [](py::handle c, py::handle a, py::handle f, py::handle ph) {
                    return Path::lissajous(to_vec<2>(c, "centre", false), to_vec<2>(a, "amplitude", false),
                                           to_vec<2>(f, "frequency", false), to_vec<2>(ph, "phases", false));
                  },
                  py::arg("centre"), py::arg("amplitude"), py::arg("frequency"), py::arg("phases") = out_vec(Vec2(Vec2::Zero())), "Xd_i = centre_i + amplitude_i sin(frequency_i t + phases_i).")
      .def_static("point_to_point",
                  [](py::handle a, py::handle b, py::handle T) {
                    return Path::point_to_point(to_vec<2>(a, "start", false), to_vec<2>(b, "goal", false),
                                                to_real(T, "duration"));
                  },
                  py::arg("start"), py::arg("goal"), py::arg("duration"),
                  "Quintic move from start to goal over duration, then hold.")
      .def_static("exciting", &Path::exciting,
                  "rac's exciting path: the paper's circle plus sines at 1.7, 2.9, 4.3, 6.1 rad/s (docs/adaptation.md).")
      .def_property("kind", [](const Path& p) { return p.kind; },
                    [](Path& p, py::object v) { p.kind = to_enum<PathKind>(v, "Path.kind"); })
      .def_property("radius", RAC_FIELD(Path, radius))
      .def_property("omega", RAC_FIELD(Path, omega))
      .def_property("phase", RAC_FIELD(Path, phase))
      .def_property("duration", RAC_FIELD(Path, duration))
      .def("validate", [](const Path& p) { p.validate(); })
      .def("__call__",
           [](const Path& p, py::handle t) {
             const Reference r = p(to_real(t, "t"));
             return py::make_tuple(Vec2(r.Xd), Vec2(r.Xd_dot), Vec2(r.Xd_ddot));
           },
           py::arg("t"), "(Xd, Xd_dot, Xd_ddot) at time t, each shape (2,).");
  RAC_VEC_PROP(path, Path, 2, centre, "[m]");
  RAC_VEC_PROP(path, Path, 2, amplitude, "[m]");
  RAC_VEC_PROP(path, Path, 2, frequency, "[rad/s]");
  RAC_VEC_PROP(path, Path, 2, phases, "[rad]");
  RAC_VEC_PROP(path, Path, 4, ms_frequency, "circle_multisine: frequencies of the sines [rad/s]");
  RAC_VEC_PROP(path, Path, 4, ms_amplitude_x, "circle_multisine: x amplitudes (sin) [m]");
  RAC_VEC_PROP(path, Path, 4, ms_amplitude_y, "circle_multisine: y amplitudes (cos) [m]");
  RAC_VEC_PROP(path, Path, 2, start, "[m]");
  RAC_VEC_PROP(path, Path, 2, goal, "[m]");

  // ---- controller ---------------------------------------------------------------------------
  py::class_<ControllerConfig> cc(m, "ControllerConfig",
                                  "Configuration of Controller; defaults are Table 2 with the corrected equations. "
                                  "Validated by Controller() and validate(): a bad field raises ValueError naming it.");
  cc.def(py::init([](py::kwargs kw) {
       auto o = py::cast(ControllerConfig{});
       apply_kwargs(o, kw, "ControllerConfig");
       o.cast<ControllerConfig&>().validate();
       return o.cast<ControllerConfig>();
     }))
      .def("validate", [](const ControllerConfig& c) { c.validate(); }, "Raise ValueError naming a bad field.")
      .def("copy", [](const ControllerConfig& c) { return c; })
      .def_property("law", [](const ControllerConfig& c) { return c.law; },
                    [](ControllerConfig& c, py::object v) { c.law = to_enum<Law>(v, "ControllerConfig.law"); })
      .def_property("known", RAC_FIELD(ControllerConfig, known), "nominal model (Table 2)")
      .def_property("alpha", RAC_FIELD(ControllerConfig, alpha), "eq. (11) [1/s]")
      .def_property("rho_mode", [](const ControllerConfig& c) { return c.rho_mode; },
                    [](ControllerConfig& c, py::object v) { c.rho_mode = to_enum<RhoMode>(v, "ControllerConfig.rho_mode"); })
      .def_property("rho", RAC_FIELD(ControllerConfig, rho), "[N m]")
      .def_property("xi_f0", RAC_FIELD(ControllerConfig, xi_f0))
      .def_property("xi_f1", RAC_FIELD(ControllerConfig, xi_f1))
      .def_property("xi_t", RAC_FIELD(ControllerConfig, xi_t))
      .def_property("robust_mode", [](const ControllerConfig& c) { return c.robust_mode; },
                    [](ControllerConfig& c, py::object v) {
                      c.robust_mode = to_enum<RobustMode>(v, "ControllerConfig.robust_mode");
                    })
      .def_property("boundary_layer", RAC_FIELD(ControllerConfig, boundary_layer), "[rad/s]")
      .def_property("Gamma", [](const ControllerConfig& c) { return ro_copy(c.Gamma); },
                    [](ControllerConfig& c, py::object v) { c.Gamma = to_gamma(v); },
                    "adaptation gain (5, 5); set from a scalar, a diagonal (5,) or a matrix")
      .def_property("projection", RAC_FIELD(ControllerConfig, projection))
      .def_property("torque_limit", RAC_FIELD(ControllerConfig, torque_limit))
      .def_property("freeze_adaptation_when_saturated", RAC_FIELD(ControllerConfig, freeze_adaptation_when_saturated))
      .def_property("regressor", [](const ControllerConfig& c) { return c.regressor; },
                    [](ControllerConfig& c, py::object v) {
                      c.regressor = to_enum<RegressorForm>(v, "ControllerConfig.regressor");
                    })
      .def_property("qdd_filter_time_constant", RAC_FIELD(ControllerConfig, qdd_filter_time_constant), "[s]")
      .def_property("dt", RAC_FIELD(ControllerConfig, dt), "controller period [s]")
      .def_property("singular_det", RAC_FIELD(ControllerConfig, singular_det), "[m^2]")
      .def_property("damping", RAC_FIELD(ControllerConfig, damping), "[m]")
      .def_property("input_limit", RAC_FIELD(ControllerConfig, input_limit))
      .def_property("has_true_parameters", RAC_FIELD(ControllerConfig, has_true_parameters))
      .def_property("fault_policy", RAC_FIELD(ControllerConfig, fault_policy),
                    "safe torque of a faulted step: nominal_gravity, gravity or hold (docs/faults.md)")
      .def_property("fault_damping", RAC_FIELD(ControllerConfig, fault_damping),
                    "D of -D qd in the gravity and hold policies [N m s/rad] (scalar broadcasts)")
      .def_property("fault_hold_time", RAC_FIELD(ControllerConfig, fault_hold_time),
                    "hold: how long the last good torque is held [s]")
      .def_property("estimator", RAC_FIELD(ControllerConfig, estimator), "gradient (paper) or composite (docs/adaptation.md)")
      .def_property("prediction_bandwidth", RAC_FIELD(ControllerConfig, prediction_bandwidth),
                    "composite: lambda of the filtered torque model [rad/s]")
      .def_property("prediction_gain", RAC_FIELD(ControllerConfig, prediction_gain), "composite: kappa")
      .def_property("prediction_normalisation", RAC_FIELD(ControllerConfig, prediction_normalisation),
                    "composite: nu of m^2 = 1 + nu |W_f|^2")
      .def_property("gain_update", RAC_FIELD(ControllerConfig, gain_update), "composite: constant or bounded_forgetting")
      .def_property("forgetting", RAC_FIELD(ControllerConfig, forgetting), "lambda_0 of bounded-gain forgetting [1/s]")
      .def_property("gain_bound", RAC_FIELD(ControllerConfig, gain_bound), "k_0: bound on |Gamma|_F")
      .def_property("dead_zone", RAC_FIELD(ControllerConfig, dead_zone), "no adaptation while |Z_q| <= dead_zone [rad/s]")
      .def_property("leakage", RAC_FIELD(ControllerConfig, leakage), "none, sigma or e_modification")
      .def_property("leakage_gain", RAC_FIELD(ControllerConfig, leakage_gain), "sigma of the leakage")
      .def_property("coulomb_velocity", RAC_FIELD(ControllerConfig, coulomb_velocity),
                    "joint Coulomb column tanh(qd / coulomb_velocity) [rad/s]")
      .def_property("prediction_gate_velocity", RAC_FIELD(ControllerConfig, prediction_gate_velocity),
                    "composite: joint i's prediction row only while |qd_i| >= it over the filter's memory [rad/s]; 0 = off");
  RAC_VEC_PROP(cc, ControllerConfig, 6, Gamma_joint,
               "gains of the joint terms [b1, b2, Fv1, Fv2, Fc1, Fc2] (0 = not estimated)");
  RAC_VEC_PROP(cc, ControllerConfig, 6, joint_max, "projection bounds of the joint terms (|b| <= max, 0 <= F <= max)");
  RAC_VEC_PROP(cc, ControllerConfig, 2, jacobian_lengths, "l1, l2 used for J [m]");
  RAC_VEC_PROP(cc, ControllerConfig, 2, K, "gain on Z_q per joint (scalar broadcasts)");
  RAC_VEC_PROP(cc, ControllerConfig, 5, P_hat0, "initial P_hat");
  RAC_VEC_PROP(cc, ControllerConfig, 5, P_min, "projection lower bounds");
  RAC_VEC_PROP(cc, ControllerConfig, 5, P_max, "projection upper bounds");
  RAC_VEC_PROP(cc, ControllerConfig, 2, tau_max, "torque limit per joint [N m]");
  RAC_VEC_PROP(cc, ControllerConfig, 2, Kp, "pd_gravity stiffness [N/m]");
  RAC_VEC_PROP(cc, ControllerConfig, 2, Kd, "pd_gravity damping [N s/m]");
  RAC_VEC_PROP(cc, ControllerConfig, 5, theta_true, "true theta, for V (diagnostics only)");

  py::class_<ControlOutput>(m, "ControlOutput", "Torque, status and diagnostics of the last step (arrays are copies).")
      .def_property_readonly("tau", [](const ControlOutput& o) { return ro_copy(o.tau); }, "[N m]")
      .def_readonly("status", &ControlOutput::status, "bits of rac.status")
      .def_property_readonly("e", [](const ControlOutput& o) { return ro_copy(o.e); }, "Xd - X [m]")
      .def_property_readonly("e_dot", [](const ControlOutput& o) { return ro_copy(o.e_dot); }, "[m/s]")
      .def_property_readonly("Z_x", [](const ControlOutput& o) { return ro_copy(o.Z_x); }, "eq. (12) [m/s]")
      .def_property_readonly("Z_q", [](const ControlOutput& o) { return ro_copy(o.Z_q); }, "eq. (16) [rad/s]")
      .def_property_readonly("q_dot_p", [](const ControlOutput& o) { return ro_copy(o.q_dot_p); })
      .def_property_readonly("q_ddot_p", [](const ControlOutput& o) { return ro_copy(o.q_ddot_p); })
      .def_property_readonly("u_a", [](const ControlOutput& o) { return ro_copy(o.u_a); }, "[N m]")
      .def_property_readonly("u_r", [](const ControlOutput& o) { return ro_copy(o.u_r); }, "[N m]")
      .def_readonly("rho", &ControlOutput::rho)
      .def_readonly("V", &ControlOutput::V, "eq. (28)")
      .def_readonly("saturated", &ControlOutput::saturated)
      .def_readonly("projected", &ControlOutput::projected);

  py::class_<Controller>(m, "Controller",
                         "Robust adaptive task-space controller, eq. (38), and its baselines (ControllerConfig.law).")
      .def(py::init([](py::handle c) {
             return c.is_none() ? Controller() : Controller(racpy::to_object<ControllerConfig>(c, "config"));
           }),
           py::arg("config") = py::none(),
           "Validate config (ValueError naming a bad field) and build the controller.")
      .def(
          "step",
          [](Controller& c, py::handle q, py::handle qd, py::handle X, py::handle Xd, py::handle Xd_dot,
             py::handle Xd_ddot, py::handle X_dot) {
            Measurement mm;
            Reference r;
            read_step_args(mm, r, q, qd, X, Xd, Xd_dot, Xd_ddot, X_dot);
            return out_vec(c.step(mm, r).tau);
          },
          py::arg("q"), py::arg("qd"), py::arg("X"), py::arg("Xd"), py::arg("Xd_dot"), py::arg("Xd_ddot"),
          py::arg("X_dot") = py::none(),
          "One control period. q [rad], qd [rad/s], X [m], Xd [m], Xd_dot [m/s], Xd_ddot [m/s^2], optional measured "
          "X_dot [m/s], each a float array of shape (2,) (ValueError otherwise). Returns tau [N m], shape (2,); "
          "diagnostics in .output.")
      .def(
          "step_into",
          [](Controller& c, py::handle tau_out, py::handle q, py::handle qd, py::handle X, py::handle Xd,
             py::handle Xd_dot, py::handle Xd_ddot) {
            const auto* out = f64_array<2>(tau_out, /*writable=*/true);
            if (!out) throw py::type_error("tau_out must be a writable float64 numpy array of shape (2,)");
            Measurement mm;
            Reference r;
            read_step_args(mm, r, q, qd, X, Xd, Xd_dot, Xd_ddot, py::none());
            const ControlOutput& o = c.step(mm, r);
            for (int i = 0; i < 2; ++i) std::memcpy(out->data + i * out->strides[0], &o.tau[i], sizeof(double));
            return o.status;
          },
          py::arg("tau_out"), py::arg("q"), py::arg("qd"), py::arg("X"), py::arg("Xd"), py::arg("Xd_dot"),
          py::arg("Xd_ddot"),
          "Allocation-free step: writes tau into tau_out (float64 array of shape (2,)) and returns the status word.")
      .def("_floor",
           [](Controller&, py::handle q, py::handle qd, py::handle X, py::handle Xd, py::handle Xd_dot,
              py::handle Xd_ddot, py::handle X_dot) {
             Measurement mm;
             Reference r;
             read_step_args(mm, r, q, qd, X, Xd, Xd_dot, Xd_ddot, X_dot);
             return out_vec(Vec2(Vec2::Zero()));
           },
           py::arg("q"), py::arg("qd"), py::arg("X"), py::arg("Xd"), py::arg("Xd_dot"), py::arg("Xd_ddot"),
           py::arg("X_dot") = py::none(),
           "The binding's cost floor (benchmarks): reads step()'s arguments the same way and returns a (2,) array of "
           "zeros, without running the controller.")
      .def("reset", &Controller::reset, "Restore P_hat0 and clear the filters.")
      .def_property("P_hat", [](const Controller& c) { return ro_copy(c.P_hat()); },
                    [](Controller& c, py::object v) { c.set_P_hat(to_vec<5>(v, "P_hat", false)); },
                    "estimate of P = theta - theta_k, shape (5,)")
      .def_property_readonly("output", &Controller::output, py::return_value_policy::reference_internal,
                             "ControlOutput of the last step.")
      .def_property_readonly("status", [](const Controller& c) { return c.output().status; })
      .def_property_readonly("theta_known", [](const Controller& c) { return ro_copy(c.theta_known()); })
      .def_property_readonly("joint_terms", [](const Controller& c) { return ro_copy(c.joint_terms()); },
                             "estimated [b1, b2, Fv1, Fv2, Fc1, Fc2] (zero unless Gamma_joint > 0)")
      .def_property_readonly("adaptation_gain", [](const Controller& c) { return ro_copy(c.adaptive_law().gain()); },
                             "current gain of the extended law (11, 11): [P_hat; joint terms]")
      .def_property_readonly("prediction_gram", [](const Controller& c) { return ro_copy(c.adaptive_law().gram()); },
                             "composite: integral of W_f^T W_f dt (11, 11), the excitation Gram matrix")
      .def_property_readonly("prediction_error", [](const Controller& c) { return ro_copy(c.adaptive_law().prediction_error()); },
                             "composite: eps of the last update [N m]")
      .def_property_readonly("config", &Controller::config);

  // ---- plant ------------------------------------------------------------------------------
  py::class_<Plant>(m, "Plant", "The true arm plus friction and disturbance, integrated by RK4 under zero-order-hold torque.")
      .def(py::init([](py::handle arm, py::handle terms, py::handle substeps) {
             return Plant(arm.is_none() ? table1_arm() : racpy::to_object<ArmParameters>(arm, "arm"),
                          terms.is_none() ? UnstructuredTerms{} : racpy::to_object<UnstructuredTerms>(terms, "terms"),
                          static_cast<int>(racpy::to_integer(substeps, "substeps", 1, 1000000)));
           }),
           py::arg("arm") = py::none(), py::arg("terms") = py::none(), py::arg("substeps") = 1,
           "Plant(arm=table1_arm(), terms=UnstructuredTerms(), substeps=1); validated.")
      .def("step", [](Plant& p, py::handle tau, py::handle dt) { p.step(to_vec<2>(tau, "tau", false), to_real(dt, "dt")); },
           py::arg("tau"), py::arg("dt"), "Advance dt [s] under tau [N m] (shape (2,)).")
      .def("acceleration",
           [](const Plant& p, py::handle t, py::handle q, py::handle qd, py::handle tau) {
             return out_vec(Vec2(p.acceleration(to_real(t, "t"), to_vec<2>(q, "q", false), to_vec<2>(qd, "qd", false),
                                                to_vec<2>(tau, "tau", false))));
           },
           py::arg("t"), py::arg("q"), py::arg("qd"), py::arg("tau"), "Forward dynamics qdd [rad/s^2].")
      .def_property("q", [](const Plant& p) { return ro_copy(p.state().q); },
                    [](Plant& p, py::object v) {
                      PlantState s = p.state();
                      s.q = to_vec<2>(v, "q", false);
                      p.set_state(s);
                    })
      .def_property("qd", [](const Plant& p) { return ro_copy(p.state().qd); },
                    [](Plant& p, py::object v) {
                      PlantState s = p.state();
                      s.qd = to_vec<2>(v, "qd", false);
                      p.set_state(s);
                    })
      .def_property("t", &Plant::time, [](Plant& p, py::handle t) { p.set_time(to_real(t, "Plant.t")); }, "plant time [s]")
      .def_property_readonly("X", [](const Plant& p) { return ro_copy(p.X()); }, "true X [m]")
      .def_property_readonly("X_dot", [](const Plant& p) { return ro_copy(p.X_dot()); }, "true J qd [m/s]")
      .def_property_readonly("arm", &Plant::arm)
      .def_property_readonly("theta_true", [](const Plant& p) { return ro_copy(p.theta_true()); })
      .def("set_masses", [](Plant& p, py::handle m1_, py::handle m2_) {
             const double m1 = to_real(m1_, "m1"), m2 = to_real(m2_, "m2");
             ArmParameters a = p.arm();
             a.m1 = m1;
             a.m2 = m2;
             a.validate("Plant.set_masses");
             p.set_masses(m1, m2);
           }, py::arg("m1"), py::arg("m2"));

  // ---- scenario and simulation ----------------------------------------------------------
  py::class_<SensorModel> sm(m, "SensorModel", "What the controller sees: delay, noise on X, encoder quantisation.");
  sm.def(py::init([](py::kwargs kw) {
      auto o = py::cast(SensorModel{});
      apply_kwargs(o, kw, "SensorModel");
      return o.cast<SensorModel>();
    }))
      .def_property("delay_samples", RAC_FIELD(SensorModel, delay_samples))
      .def_property("x_noise_std", RAC_FIELD(SensorModel, x_noise_std), "[m]")
      .def_property("encoder_resolution", RAC_FIELD(SensorModel, encoder_resolution), "[rad]")
      .def_property("seed", RAC_FIELD(SensorModel, seed))
      .def_property("measure_x_dot", RAC_FIELD(SensorModel, measure_x_dot))
      .def_property("dropout_start", RAC_FIELD(SensorModel, dropout_start), "sensor dropout from this time [s]")
      .def_property("dropout_duration", RAC_FIELD(SensorModel, dropout_duration),
                    "sensor dropout length [s] (NaN measurements; 0 = none)")
      .def_property("dropout_joints", RAC_FIELD(SensorModel, dropout_joints),
                    "the dropout takes q and qd too (else only X, X_dot)");
  py::class_<PayloadEvent> pe(m, "PayloadEvent", "m1, m2 scaled at time (a payload).");
  pe.def(py::init([](py::kwargs kw) {
      auto o = py::cast(PayloadEvent{});
      apply_kwargs(o, kw, "PayloadEvent");
      return o.cast<PayloadEvent>();
    }))
      .def_property("enabled", RAC_FIELD(PayloadEvent, enabled))
      .def_property("time", RAC_FIELD(PayloadEvent, time))
      .def_property("m1_scale", RAC_FIELD(PayloadEvent, m1_scale))
      .def_property("m2_scale", RAC_FIELD(PayloadEvent, m2_scale));

  py::class_<Scenario> sc(m, "Scenario", "Everything one closed-loop run needs (sub-objects are edited in place).");
  sc.def(py::init([](py::kwargs kw) {
       auto o = py::cast(Scenario{});
       apply_kwargs(o, kw, "Scenario");
       return o.cast<Scenario>();
     }))
      .def("validate", [](const Scenario& s) { s.validate(); })
      .def("steps", [](const Scenario& s) { s.validate(); return s.steps(); },
           "Controller periods of the run: round(duration / controller.dt) (ValueError if invalid).")
      .def("log_rows", [](const Scenario& s) { s.validate(); return s.log_rows(); },
           "Rows of its log: steps() // log_every + 1.")
      .def("copy", [](const Scenario& s) { return s; })
      .def("__copy__", [](const Scenario& s) { return s; })
      .def("__deepcopy__", [](const Scenario& s, py::dict) { return s; })
      .def_property("arm", RAC_FIELD(Scenario, arm))
      .def_property("terms", RAC_FIELD(Scenario, terms))
      .def_property("controller", RAC_FIELD(Scenario, controller))
      .def_property("path", RAC_FIELD(Scenario, path))
      .def_property("substeps", RAC_FIELD(Scenario, substeps))
      .def_property("sensor", RAC_FIELD(Scenario, sensor))
      .def_property("payload", RAC_FIELD(Scenario, payload))
      .def_property("duration", RAC_FIELD(Scenario, duration), "[s]")
      .def_property("log_every", RAC_FIELD(Scenario, log_every))
      .def_property("max_joint_speed", RAC_FIELD(Scenario, max_joint_speed), "[rad/s]")
      .def_property("max_log_bytes", RAC_FIELD(Scenario, max_log_bytes),
                    "memory budget of the run's log [bytes] (default 4 GiB); validate() refuses more")
      .def_property("q0", [](const Scenario& s) { return ro_copy(s.initial.q); },
                    [](Scenario& s, py::object v) { s.initial.q = to_vec<2>(v, "Scenario.q0", false); }, "q(0) [rad]")
      .def_property("qd0", [](const Scenario& s) { return ro_copy(s.initial.qd); },
                    [](Scenario& s, py::object v) { s.initial.qd = to_vec<2>(v, "Scenario.qd0", false); }, "qd(0) [rad/s]");

  m.def("paper_scenario", &paper_scenario, "Tables 1-2 as printed, corrected equations, Slotine-Li regressor.");
  m.def("paper_literal_scenario", &paper_literal_scenario, "paper with the printed acceleration regressor.");
  m.def("tuned_scenario", &tuned_scenario, "rac's configuration meeting the paper's claim at 1 kHz.");
  m.def("identify_scenario", &identify_scenario, "tuned on the exciting path, viscous friction estimated too.");
  m.def("tuned_noise_scenario", &tuned_noise_scenario, "tuned with 0.05 mm X noise and the complementary X filter.");
  m.def("initial_state_for_error",
        [](py::handle arm, py::handle path, py::object e0) {
          PlantState s = initial_state_for_error(racpy::to_object<ArmParameters>(arm, "arm"),
                                                 racpy::to_object<Path>(path, "path"), to_vec<2>(e0, "e0", false));
          return Vec2(s.q);
        },
        py::arg("arm"), py::arg("path"), py::arg("e0") = out_vec(Vec2(0.045, 0.026)),
        "q(0) (elbow up) with Xd(0) - X(0) = e0 [m], at rest.");

  m.def("simulate",
        [](const py::handle& scenario) {
          const Scenario& s = racpy::to_object<Scenario>(scenario, "scenario");
          s.validate();  // ValueError before log_rows() is asked of it
          // Ctrl-C: the log's fill and the run ask `poll` (every 2^16 rows, every kPollPeriods
          // periods); every 20 ms of wall time it takes the GIL for PyErr_CheckSignals (main
          // thread only; a no-op elsewhere). It is called with the GIL released.
          std::optional<py::error_already_set> pyerr;
          auto last = std::chrono::steady_clock::now();
          auto poll = [&]() noexcept {
            const auto now = std::chrono::steady_clock::now();
            if (now - last < std::chrono::milliseconds(20)) return false;
            last = now;
            py::gil_scoped_acquire acquire;
            if (PyErr_CheckSignals() == 0) return false;
            try {
              pyerr.emplace();
            } catch (...) {
            }
            return true;
          };
          const auto out_of_memory = [&s]() {
            racpy::raise(PyExc_MemoryError, "simulate: the log of " + std::to_string(s.log_rows()) + " rows (" +
                                                std::to_string(s.log_rows() * kLogBytesPerRow) +
                                                " bytes) cannot be allocated");
          };
          // A log of gigabytes takes seconds to fault in: it is sized here, without the GIL and
          // in chunks that poll, so that Simulation's constructor finds it sized.
          SimulationLog storage = LogPool::get().take(s.log_rows());
          bool oom = false;
          {
            py::gil_scoped_release release;
            try {
              storage.resize_rows(s.log_rows(), poll);
            } catch (const std::bad_alloc&) {
              oom = true;
            }
          }
          if (pyerr) throw std::move(*pyerr);
          if (oom) out_of_memory();
          std::optional<Simulation> sim;
          try {
            sim.emplace(s, std::move(storage));
          } catch (const std::bad_alloc&) {
            out_of_memory();
          }
          {
            py::gil_scoped_release release;
            sim->run(poll);
          }
          if (pyerr) throw std::move(*pyerr);
          return log_to_dict(std::move(sim->log()));
        },
        py::arg("scenario"),
        "Run the closed loop in C++ (GIL released; Ctrl-C stops it within about 20 ms); returns a dict of numpy "
        "arrays.");
  m.def("simulate_batch",
        [](const py::handle& scenarios, const py::handle& threads_, const py::object& progress) {
          const std::vector<Scenario> scs = racpy::to_objects<Scenario>(scenarios, "scenarios");
          const int threads = static_cast<int>(racpy::to_integer(threads_, "threads", 1, 4096));
          const std::size_t n = scs.size();
          for (std::size_t i = 0; i < n; ++i) {  // ValueError before any work, naming the run
            try {
              scs[i].validate();
            } catch (const std::invalid_argument& e) {
              throw py::value_error("simulate_batch: run " + std::to_string(i) + " of " + std::to_string(n) + ": " +
                                    e.what());
            }
          }
          std::vector<SimulationLog> logs(n), storage;
          storage.reserve(n);
          for (const auto& s : scs) storage.push_back(LogPool::get().take(s.log_rows()));
          racpy::watch(
              [&](std::atomic<bool>& stop, std::atomic<std::size_t>& done) {
                run_batch(
                    n, threads, stop,
                    [&](std::size_t i) {
                      const auto stopped = [&stop]() noexcept { return stop.load(std::memory_order_relaxed); };
                      // sized in chunks that poll (a log of gigabytes takes seconds to fault in)
                      if (!storage[i].resize_rows(scs[i].log_rows(), stopped)) return;
                      Simulation sim(scs[i], std::move(storage[i]));
                      sim.run(stopped);
                      logs[i] = std::move(sim.log());
                    },
                    &done);
              },
              n, progress, "simulate_batch:");
          py::list out;
          for (auto& L : logs) out.append(log_to_dict(std::move(L)));
          return out;
        },
        py::arg("scenarios"), py::arg("threads") = 2, py::arg("progress") = py::none(),
        "Run independent scenarios on a C++ thread pool (GIL released); returns a list of dicts. progress(n), when "
        "given, is called with the number of newly finished runs. A run that fails stops the batch: ValueError or "
        "MemoryError naming it; Ctrl-C or an exception of progress stops it too, and is re-raised.");

  m.def("_log_pool",
        [] {
          auto [n, b] = LogPool::get().info();
          return py::make_tuple(n, b);
        },
        "(logs, bytes) held for recycling by simulate() (at most 32 logs, 64 MiB).");
  m.def("_log_pool_clear", [] { LogPool::get().clear(); }, "Free the recycled logs.");

  bind_study(m);
  bind_chain(m);
  bind_task(m);
}

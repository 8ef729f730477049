// Python bindings of the task-space scenarios on chains (rac/task/): the closed loop
// of `panda_payload` and `ur5_pose` in C++ with the GIL released, returned as numpy
// arrays (python/rac/task_scenarios.py wraps them in TaskResult).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <optional>
#include <string>
#include <vector>

#include "rac/task/scenarios.hpp"
#include "task_log.hpp"

namespace py = pybind11;
using namespace rac;

namespace {

using racpy::out;

Law law_of(const std::string& s) {
  if (s == "proposed") return Law::proposed;
  if (s == "computed_torque") return Law::computed_torque;
  if (s == "adaptive") return Law::adaptive;
  if (s == "robust") return Law::robust;
  if (s == "pd_gravity") return Law::pd_gravity;
  throw py::value_error("law must be one of proposed, computed_torque, adaptive, robust, pd_gravity (got '" + s + "')");
}

template <int N, template <class> class TaskT>
py::dict simulate_scenario(ChainTaskScenario<N, TaskT> sc, std::optional<double> duration,
                           std::optional<std::string> law, std::optional<double> nominal_scale,
                           std::optional<double> payload_time, std::optional<double> payload_mass,
                           std::optional<bool> identify) {
  if (duration) sc.duration = *duration;
  if (identify) sc.identify = *identify;
  if (law) sc.controller.law = law_of(*law);
  if (nominal_scale) sc.nominal_scale = *nominal_scale;
  if (payload_time) sc.payload_time = *payload_time;
  if (payload_mass) {
    if (!(*payload_mass >= 0.0))
      throw py::value_error("payload_mass must be >= 0 (got " + std::to_string(*payload_mass) + ")");
    const double m0 = sc.payload[0];
    if (*payload_mass == 0.0) sc.payload_enabled = false;
    else if (m0 > 0.0) sc.payload *= *payload_mass / m0;
  }
  std::optional<ChainTaskSimulation<N, TaskT>> sim;
  try {
    sim.emplace(sc);
  } catch (const std::invalid_argument& e) {
    throw py::value_error(e.what());
  }
  {
    py::gil_scoped_release release;
    sim->run();
  }
  return racpy::task_log_dict(sim->log(), racpy::task_log_info(sc, sim->truth()));
}

// One scenario's controller and reference, stepped from Python (the MuJoCo plant of
// python/rac/mujoco.py drives it): step(q, qd, t) -> tau.
template <int N, template <class> class TaskT>
class TaskLoop {
 public:
  using Sc = ChainTaskScenario<N, TaskT>;
  using Ctrl = typename Sc::Controller;
  explicit TaskLoop(const Sc& sc)
      : sc_((sc.validate(), sc)), truth_(sc.arm), ctrl_(ChainModel<N>(sc.nominal_model(), sc.unknown), sc.controller) {
    if (sc_.identify) id_.emplace(sc_.nominal_model(), sc_.identifier);
  }
  py::array_t<double> step(py::array_t<double, py::array::c_style | py::array::forcecast> q,
                           py::array_t<double, py::array::c_style | py::array::forcecast> qd, double t) {
    if (q.size() != N || qd.size() != N) throw py::value_error("q and qd must have " + std::to_string(N) + " entries");
    typename Ctrl::Measurement m;
    for (int i = 0; i < N; ++i) m.q[i] = q.data()[i], m.qd[i] = qd.data()[i];
    const auto& o = ctrl_.step(m, sc_.path(t));
    if (id_) {
      if (id_->update(m.q, m.qd, tau_prev_)) events_.push_back(t);
      tau_prev_ = o.tau;
    }
    return out(o.tau);
  }
  /// The load identifier's payload (10, tip frame), zeros without an identifier.
  py::array_t<double> payload_identified() const {
    return out(id_ ? id_->payload() : Params10(Params10::Zero()));
  }
  const std::vector<double>& load_events() const { return events_; }
  py::dict reference(double t) const {
    const TaskReference r = sc_.path(t);
    py::dict d;
    d["p"] = out(r.p);
    py::array_t<double> R({3, 3});
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) R.mutable_data()[3 * i + j] = r.R(i, j);
    d["R"] = R;
    return d;
  }
  py::array_t<double> tip_pose(py::array_t<double, py::array::c_style | py::array::forcecast> q) {
    JointVec<N> qq;
    for (int i = 0; i < N; ++i) qq[i] = q.data()[i];
    forward_kinematics(truth_, data_, qq);
    py::array_t<double> T({4, 4});
    Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
    M.topLeftCorner<3, 3>() = data_.oMtip.R;
    M.topRightCorner<3, 1>() = data_.oMtip.p;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) T.mutable_data()[4 * i + j] = M(i, j);
    return T;
  }
  py::array_t<double> mass_matrix(py::array_t<double, py::array::c_style | py::array::forcecast> q) {
    JointVec<N> qq;
    for (int i = 0; i < N; ++i) qq[i] = q.data()[i];
    JointMat<N> M;
    crba(truth_, data_, qq, M);
    py::array_t<double> A({N, N});
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < N; ++j) A.mutable_data()[N * i + j] = M(i, j);
    return A;
  }
  /// C(q, qd) qd + g(q) of the true arm (no friction).
  py::array_t<double> bias(py::array_t<double, py::array::c_style | py::array::forcecast> q,
                           py::array_t<double, py::array::c_style | py::array::forcecast> qd) {
    JointVec<N> qq, vv;
    for (int i = 0; i < N; ++i) qq[i] = q.data()[i], vv[i] = qd.data()[i];
    return out(rnea(truth_, data_, qq, vv, JointVec<N>(JointVec<N>::Zero())));
  }
  const Sc& scenario() const { return sc_; }
  Ctrl& controller() { return ctrl_; }
  const SerialChain<N>& truth() const { return truth_; }

 private:
  Sc sc_;
  SerialChain<N> truth_;
  ChainData<N> data_;
  Ctrl ctrl_;
  std::optional<adaptation::LoadIdentifier<N>> id_;
  JointVec<N> tau_prev_ = JointVec<N>::Zero();
  std::vector<double> events_;
};

template <int N, template <class> class TaskT>
void bind_loop(py::module_& m, const char* cls) {
  using L = TaskLoop<N, TaskT>;
  py::class_<L>(m, cls, "A task scenario's controller and reference stepped from Python (rac.mujoco drives it).")
      .def("step", &L::step, py::arg("q"), py::arg("qd"), py::arg("t"), "tau of the controller at (q, qd), time t")
      .def("reference", &L::reference, py::arg("t"))
      .def("tip_pose", &L::tip_pose, py::arg("q"), "4 x 4 pose of the tip of the true arm")
      .def("mass_matrix", &L::mass_matrix, py::arg("q"), "M(q) of the true arm (no payload)")
      .def("bias", &L::bias, py::arg("q"), py::arg("qd"), "C(q, qd) qd + g(q) of the true arm (no payload)")
      .def_property_readonly("q0", [](const L& l) { return out(l.scenario().q0); })
      .def_property_readonly("dt", [](const L& l) { return l.scenario().controller.dt; })
      .def_property_readonly("duration", [](const L& l) { return l.scenario().duration; })
      .def_property_readonly("substeps", [](const L& l) { return l.scenario().substeps; })
      .def_property_readonly("payload_time", [](const L& l) { return l.scenario().payload_enabled ? l.scenario().payload_time : -1.0; })
      .def_property_readonly("payload_true", [](const L& l) { return out(l.scenario().payload_enabled ? l.scenario().payload : Params10(Params10::Zero())); })
      .def_property_readonly("last_link_with_payload", [](const L& l) {
        return out(Params10(l.truth().parameters_with_payload(l.scenario().payload).template tail<10>()));
      }, "link N's 10 parameters (F_N) with the payload added")
      .def_property_readonly("last_link", [](const L& l) { return out(Params10(l.truth().parameters().template tail<10>())); })
      .def_property_readonly("friction_viscous", [](const L& l) { return out(l.scenario().friction.viscous); })
      .def_property_readonly("friction_coulomb", [](const L& l) { return out(l.scenario().friction.coulomb); })
      .def_property_readonly("friction_eps", [](const L& l) { return l.scenario().friction.eps; })
      .def_property_readonly("urdf_damping", [](const L& l) { return out(l.truth().damping()); })
      .def_property_readonly("effort", [](const L& l) { return out(effort_or_default(l.truth())); })
      .def_property_readonly("P_hat", [](L& l) { return out(l.controller().P_hat()); })
      .def_property_readonly("status", [](L& l) { return l.controller().output().status; })
      .def_property_readonly("payload_identified", &L::payload_identified,
                             "the load identifier's payload estimate (10, tip frame; zeros before a load event)")
      .def_property_readonly("load_events", &L::load_events, "times [s] of the load events the identifier declared")
      .def_property_readonly("identify", [](const L& l) { return l.scenario().identify; },
                             "whether the load identifier runs beside the controller")
      .def_property_readonly("orientation_logged", [](const L& l) { return l.scenario().orientation_logged; })
      .def_property_readonly("name", [](const L& l) { return l.scenario().name; });
}

}  // namespace

void bind_task(py::module_& m) {
  m.def("task_scenario_names", []() { return std::vector<std::string>{"panda_payload", "ur5_pose"}; },
        "Names of the task-space scenarios on chains (rac/task/scenarios.hpp).");
  m.def(
      "simulate_task",
      [](const std::string& name, std::optional<double> duration, std::optional<std::string> law,
         std::optional<double> nominal_scale, std::optional<double> payload_time,
         std::optional<double> payload_mass, std::optional<bool> identify) -> py::dict {
        if (name == "panda_payload")
          return simulate_scenario(panda_payload_scenario(), duration, law, nominal_scale, payload_time, payload_mass,
                                   identify);
        if (name == "ur5_pose")
          return simulate_scenario(ur5_pose_scenario(), duration, law, nominal_scale, payload_time, payload_mass,
                                   identify);
        throw py::value_error("scenario must be one of panda_payload, ur5_pose (got '" + name + "')");
      },
      py::arg("name"), py::arg("duration") = py::none(), py::arg("law") = py::none(),
      py::arg("nominal_scale") = py::none(), py::arg("payload_time") = py::none(),
      py::arg("payload_mass") = py::none(), py::arg("identify") = py::none(),
      "Run a task scenario's closed loop in C++ (GIL released); returns a dict of numpy arrays.");
  bind_loop<7, Position3>(m, "PandaPayloadLoop");
  bind_loop<6, Pose6>(m, "Ur5PoseLoop");
  m.def("task_loop", [](const std::string& name) -> py::object {
        if (name == "panda_payload") return py::cast(TaskLoop<7, Position3>(panda_payload_scenario()));
        if (name == "ur5_pose") return py::cast(TaskLoop<6, Pose6>(ur5_pose_scenario()));
        throw py::value_error("scenario must be one of panda_payload, ur5_pose (got '" + name + "')");
      }, py::arg("name"), "The controller and reference of a task scenario, stepped from Python.");
}

// Python bindings of the task-space controller on serial chains (rac/task/): a scenario
// given as data (python/src/chain_spec.hpp: the dict rac.Scenario writes) run in C++
// with the GIL released (simulate_chain), the shipped scenarios as data
// (chain_scenario), and the controller stepped from Python (TaskLoop, behind
// rac.TaskController and rac.mujoco). The joint count and the task are read from the
// scenario at run time (dispatch below).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <optional>
#include <string>
#include <vector>

#include "chain_spec.hpp"
#include "convert.hpp"
#include "rac/task/scenarios.hpp"
#include "support.hpp"
#include "task_log.hpp"
#include "task_study.hpp"

namespace py = pybind11;
using namespace rac;

namespace {

using racpy::out;
using racpy::out_mat;

/// One instantiation per task serves every joint count (kDynamicJoints: 1 to kMaxJoints,
/// storage for the maximum inline); dispatch() picks the task from a scenario dict and
/// calls Op<kDynamicJoints, Task>::run(spec).
template <template <int, template <class> class> class Op, template <class> class TaskT>
py::object dispatch_n(int n, const py::dict& spec) {
  if (n < 1 || n > kMaxJoints)
    throw py::value_error("scenario.arm has " + std::to_string(n) + " moving joints; rac supports 1 to " +
                          std::to_string(kMaxJoints));
  return Op<kDynamicJoints, TaskT>::run(spec);
}

template <template <int, template <class> class> class Op>
py::object dispatch(const py::dict& spec) {
  if (!spec.contains("arm") || !py::isinstance<py::dict>(spec["arm"])) throw py::value_error("scenario.arm is missing");
  const py::dict arm = spec["arm"].cast<py::dict>();
  if (!arm.contains("joints")) throw py::value_error("scenario.arm.joints is missing");
  const int n = static_cast<int>(py::len(arm["joints"]));
  const std::string task = spec.contains("task") ? std::string(py::str(spec["task"])) : std::string("position");
  if (task == "position") return dispatch_n<Op, Position3>(n, spec);
  if (task == "pose") {
    if (n < 6) throw py::value_error("scenario.task 'pose' needs at least 6 moving joints (the arm has " +
                                     std::to_string(n) + "); use task 'position'");
    return dispatch_n<Op, Pose6>(n, spec);
  }
  throw py::value_error("scenario.task must be 'position' or 'pose' (got '" + task + "')");
}

/// The closed loop of a scenario dict (GIL released; Ctrl-C stops it within about 20 ms).
template <int N, template <class> class TaskT>
struct SimulateOp {
  static py::object run(const py::dict& spec) {
    const ChainTaskScenario<N, TaskT> sc = racpy::scenario_from_dict<N, TaskT>(spec);
    std::optional<ChainTaskSimulation<N, TaskT>> sim;
    const auto out_of_memory = [&sc]() {
      racpy::raise(PyExc_MemoryError, "simulate: the log of " + std::to_string(sc.steps() + 1) +
                                          " rows cannot be allocated (shorten the duration)");
    };
    try {
      sim.emplace(sc, DeferLog{});
    } catch (const std::invalid_argument& e) {
      throw py::value_error(e.what());
    } catch (const std::bad_alloc&) {
      out_of_memory();
    }
    // The log (up to Scenario.max_log_bytes, seconds to fault in) is sized with the GIL
    // released and in chunks that read the stop flag, so that Ctrl-C need not wait for it.
    bool oom = false;
    racpy::watch(
        [&](std::atomic<bool>& stop, std::atomic<std::size_t>&) {
          try {
            if (!sim->size_log(&stop)) return;
          } catch (const std::bad_alloc&) {
            oom = true;
            return;
          }
          sim->run(&stop);
        },
        1, py::none(), "simulate");
    if (oom) out_of_memory();
    racpy::TaskLogInfo info = racpy::task_log_info(sim->scenario(), sim->truth());
    info.observer_intensity = sim->observer_intensities();
    return racpy::task_log_dict(sim->log(), info);
  }
};

/// A scenario dict made valid and complete (every field present, as the C++ run sees it).
template <int N, template <class> class TaskT>
struct NormaliseOp {
  static py::object run(const py::dict& spec) {
    return racpy::scenario_to_dict(racpy::scenario_from_dict<N, TaskT>(spec));
  }
};

/// A scenario's controller (with its load identifier, when the scenario runs one) and
/// reference, stepped from Python: rac.TaskController and the MuJoCo plant of
/// python/rac/mujoco.py drive it. The true arm's terms (tip_pose, mass_matrix, bias) are
/// for the simulated plants, never read by the controller.
template <int N, template <class> class TaskT>
class TaskLoop {
 public:
  using Sc = ChainTaskScenario<N, TaskT>;
  using Ctrl = typename Sc::Controller;
  static constexpr int M = Ctrl::M;
  using VecN = JointVec<N>;

  explicit TaskLoop(const Sc& sc)
      : sc_((sc.validate(), sc)), truth_(sc.arm), ctrl_(ChainModel<N>(sc.nominal_model(), sc.unknown), sc.controller) {
    if (sc_.identify) id_.emplace(sc_.nominal_model(), sc_.identifier);
    tau_prev_ = VecN::Zero(truth_.dof());
  }
  int dof() const noexcept { return truth_.dof(); }

  /// tau at (q, qd) for the reference `r`; the identifier (if any) sees (q, qd) and the
  /// torque of the previous call, as in ChainTaskSimulation.
  const typename Ctrl::Output& step_ref(py::handle q, py::handle qd, const TaskReference& r, py::handle x, double t) {
    typename Ctrl::Measurement m;
    m.q = racpy::read_vector<VecN>(q, "q", dof(), false);
    m.qd = racpy::read_vector<VecN>(qd, "qd", dof(), false);
    if (!x.is_none()) {
      m.has_position = true;
      m.position = racpy::read_vec<3>(x, "x", false);
    }
    const auto& o = ctrl_.step(m, r);  // non-finite q or qd: a status, never a NaN torque
    if (id_) {  // as in ChainTaskSimulation: the controller's status gates the sample
      if (id_->update(m.q, m.qd, tau_prev_, o.status)) events_.push_back(t - (id_->time() - id_->last_event_time()));  // at its detection
      tau_prev_ = o.tau;
    }
    return o;
  }
  py::array_t<double> step(py::handle q, py::handle qd, double t, py::handle x) {
    if (!std::isfinite(t)) throw py::value_error("t must be finite");
    return out(step_ref(q, qd, sc_.path(t), x, t).tau);
  }
  TaskReference reference_of(py::handle p, py::handle p_dot, py::handle p_ddot, py::handle R, py::handle omega,
                              py::handle omega_dot) const {
    TaskReference r;
    r.p = racpy::read_vec<3>(p, "p_d");
    r.p_dot = racpy::read_vec<3>(p_dot, "p_d_dot");
    r.p_ddot = racpy::read_vec<3>(p_ddot, "p_d_ddot");
    if (M == 6) {
      if (R.is_none()) throw py::value_error("R_d is required by the pose task");
      r.R = racpy::read_matrix<Eigen::Matrix3d>(R, "R_d", 3, 3);
      if (!omega.is_none()) r.omega = racpy::read_vec<3>(omega, "omega_d");
      if (!omega_dot.is_none()) r.omega_dot = racpy::read_vec<3>(omega_dot, "omega_d_dot");
    }
    return r;
  }
  py::dict reference(double t) const {
    const TaskReference r = sc_.path(t);
    py::dict d;
    d["p"] = out(r.p);
    d["p_dot"] = out(r.p_dot);
    d["p_ddot"] = out(r.p_ddot);
    d["R"] = out_mat(r.R);
    d["omega"] = out(r.omega);
    d["omega_dot"] = out(r.omega_dot);
    return d;
  }
  py::dict output() const {
    const auto& o = ctrl_.output();
    py::dict d;
    d["tau"] = out(o.tau);
    d["status"] = o.status;
    d["e"] = out(o.e);
    d["e_dot"] = out(o.e_dot);
    d["Z_x"] = out(o.Z_x);
    d["Z_q"] = out(o.Z_q);
    d["q_dot_p"] = out(o.q_dot_p);
    d["q_ddot_p"] = out(o.q_ddot_p);
    d["u_a"] = out(o.u_a);
    d["u_r"] = out(o.u_r);
    d["rho"] = o.rho;
    d["manipulability"] = o.manipulability;
    d["saturated"] = o.saturated;
    d["projected"] = o.projected;
    return d;
  }
  void reset() {
    ctrl_.reset();
    if (id_) id_->reset();
    tau_prev_.setZero(dof());
    events_.clear();
  }
  /// The load identifier's payload (10, tip frame), zeros without an identifier.
  py::array_t<double> payload_identified() const {
    return out(id_ ? id_->payload() : Params10(Params10::Zero()));
  }
  const std::vector<double>& load_events() const { return events_; }
  /// Samples the identifier did not use: {"faulted": n, "stale": n} (zeros without one).
  py::dict identifier_skipped() const {
    py::dict d;
    d["faulted"] = id_ ? id_->faulted_samples() : 0;
    d["stale"] = id_ ? id_->stale_samples() : 0;
    return d;
  }
  py::array_t<double> tip_pose(py::handle q) {
    forward_kinematics(truth_, data_, racpy::read_vector<VecN>(q, "q", dof()));
    return racpy::transform_array(data_.oMtip);
  }
  py::array_t<double> mass_matrix(py::handle q) {
    JointMat<N> Mq;
    crba(truth_, data_, racpy::read_vector<VecN>(q, "q", dof()), Mq);
    return out_mat(Mq);
  }
  /// C(q, qd) qd + g(q) of the true arm (no friction).
  py::array_t<double> bias(py::handle q, py::handle qd) {
    return out(rnea(truth_, data_, racpy::read_vector<VecN>(q, "q", dof()), racpy::read_vector<VecN>(qd, "qd", dof()),
                    VecN(VecN::Zero(dof()))));
  }
  const Sc& scenario() const { return sc_; }
  Ctrl& controller() { return ctrl_; }
  const Ctrl& controller() const { return ctrl_; }
  const SerialChain<N>& truth() const { return truth_; }

 private:
  Sc sc_;
  SerialChain<N> truth_;
  ChainData<N> data_;
  Ctrl ctrl_;
  std::optional<adaptation::LoadIdentifier<N>> id_;
  VecN tau_prev_;
  std::vector<double> events_;
};

template <int N, template <class> class TaskT>
struct LoopOp {
  static py::object run(const py::dict& spec) {
    const ChainTaskScenario<N, TaskT> sc = racpy::scenario_from_dict<N, TaskT>(spec);
    try {
      return py::cast(TaskLoop<N, TaskT>(sc));
    } catch (const std::invalid_argument& e) {
      throw py::value_error(e.what());
    }
  }
};

template <int N, template <class> class TaskT>
void bind_loop(py::module_& m) {
  using L = TaskLoop<N, TaskT>;
  const std::string cls = std::string("TaskLoop_") + TaskT<ChainModel<N>>::name;
  py::class_<L>(m, cls.c_str(),
                "A scenario's controller, load identifier and reference, stepped from Python (rac.TaskController, "
                "rac.mujoco).")
      .def("step", &L::step, py::arg("q"), py::arg("qd"), py::arg("t"), py::arg("x") = py::none(),
           "tau of the controller at (q, qd) for the scenario's reference at time t [s]; x: a measured tip position")
      .def("step_reference",
           [](L& l, py::handle q, py::handle qd, py::handle p, py::handle p_dot, py::handle p_ddot, py::handle R,
              py::handle omega, py::handle omega_dot, py::handle x, double t) {
             const TaskReference r = l.reference_of(p, p_dot, p_ddot, R, omega, omega_dot);
             return out(l.step_ref(q, qd, r, x, t).tau);
           },
           py::arg("q"), py::arg("qd"), py::arg("p_d"), py::arg("p_d_dot"), py::arg("p_d_ddot"),
           py::arg("R_d") = py::none(), py::arg("omega_d") = py::none(), py::arg("omega_d_dot") = py::none(),
           py::arg("x") = py::none(), py::arg("t") = 0.0, "tau for an explicit reference")
      .def("step_into",
           [](L& l, py::array_t<double> tau_out, py::handle q, py::handle qd, double t, py::handle x) {
             const int n = l.dof();
             if (tau_out.ndim() != 1 || tau_out.shape(0) != n || !tau_out.writeable())
               throw py::value_error("tau_out must be a writable float64 array of shape (" + std::to_string(n) + ",)");
             if (!std::isfinite(t)) throw py::value_error("t must be finite");
             const auto& o = l.step_ref(q, qd, l.scenario().path(t), x, t);
             auto w = tau_out.mutable_unchecked<1>();
             for (int i = 0; i < n; ++i) w(i) = o.tau[i];
             return o.status;
           },
           py::arg("tau_out"), py::arg("q"), py::arg("qd"), py::arg("t"), py::arg("x") = py::none(),
           "step() writing tau into tau_out; returns the status word")
      .def("reset", &L::reset, "Back to the initial estimate (and an empty identifier).")
      .def("reference", &L::reference, py::arg("t"), "The scenario's reference at t: p, p_dot, p_ddot, R, omega, omega_dot")
      .def("output", &L::output, "Diagnostics of the last step (rac/task/task_types.hpp TaskControlOutput)")
      .def("tip_pose", &L::tip_pose, py::arg("q"), "4 x 4 pose of the tip of the true arm")
      .def("mass_matrix", &L::mass_matrix, py::arg("q"), "M(q) of the true arm (no payload)")
      .def("bias", &L::bias, py::arg("q"), py::arg("qd"), "C(q, qd) qd + g(q) of the true arm (no payload)")
      .def("scenario", [](const L& l) { return racpy::scenario_to_dict(l.scenario()); }, "The scenario as a dict")
      .def_property_readonly("dof", &L::dof)
      .def_property_readonly("task", [](const L&) { return std::string(TaskT<ChainModel<N>>::name); })
      .def_property_readonly("q0", [](const L& l) { return out(l.scenario().q0); })
      .def_property_readonly("dt", [](const L& l) { return l.scenario().controller.dt; })
      .def_property_readonly("duration", [](const L& l) { return l.scenario().duration; })
      .def_property_readonly("substeps", [](const L& l) {
        return stable_substeps(l.scenario().substeps, l.scenario().controller.dt,
                               friction_stiffness(l.truth(), l.scenario().friction, l.scenario().q0));
      })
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
      .def_property_readonly("P_hat", [](const L& l) { return out(l.controller().P_hat()); })
      .def_property_readonly("status", [](const L& l) { return l.controller().output().status; })
      .def_property_readonly("payload_identified", &L::payload_identified,
                             "the load identifier's payload estimate (10, tip frame; zeros before a load event)")
      .def_property_readonly("load_events", &L::load_events, "times [s] of the load events the identifier declared")
      .def_property_readonly("identifier_skipped", &L::identifier_skipped,
                             "samples the load identifier did not use: faulted (the controller's status or a "
                             "non-finite value) and stale (repeated bitwise: a frozen sensor)")
      .def_property_readonly("identify", [](const L& l) { return l.scenario().identify; },
                             "whether the load identifier runs beside the controller")
      .def_property_readonly("orientation_logged", [](const L& l) { return l.scenario().orientation_logged; })
      .def_property_readonly("name", [](const L& l) { return l.scenario().name; });
}


py::dict shipped_scenario(const std::string& name) {
  if (name == "panda_payload") return racpy::scenario_to_dict(panda_payload_scenario());
  if (name == "ur5_pose") return racpy::scenario_to_dict(ur5_pose_scenario());
  if (name == "panda_identify") return racpy::scenario_to_dict(panda_identify_scenario());
  throw py::value_error("chain scenario must be one of panda_payload, ur5_pose, panda_identify (got '" + name + "')");
}

/// IK start and path walk for a description of any compiled joint count (configuration time).
template <int N, template <class> class TaskT>
struct StartOp {
  static py::object run(const py::dict& spec) {
    const ChainDescription arm = racpy::description_from_dict(spec["arm"].cast<py::dict>());
    const TaskPath path = racpy::path_from_dict(racpy::spec_detail::get_dict(spec, "path", "scenario"), "scenario.path");
    const Eigen::Vector3d e0 = racpy::read_vec<3>(spec["e0"], "e0");
    const int n = static_cast<int>(arm.joints.size());
    const JointVec<N> seed = racpy::read_vector<JointVec<N>>(spec["seed"], "seed", n);
    try {
      const SerialChain<N> chain(arm);
      return out(initial_configuration(chain, path, e0, seed, TaskT<ChainModel<N>>::M == 6,
                                       spec.contains("name") ? std::string(py::str(spec["name"])) : "scenario"));
    } catch (const std::invalid_argument& e) {
      throw py::value_error(e.what());
    }
  }
};

/// The true arm of a scenario as the plant its closed loop integrates (rac/chain/plant.hpp):
/// the URDF's friction (Coulomb as sign), the scenario's unmodelled friction, the payload
/// from its time to its release, the RK4 substeps the loop uses, the initial state.
template <int N, template <class> class TaskT>
struct PlantOp {
  static py::object run(const py::dict& spec) {
    const ChainTaskScenario<N, TaskT> sc = racpy::scenario_from_dict<N, TaskT>(spec);
    static_assert(N == kDynamicJoints, "the bindings run every arm on the kDynamicJoints loop");
    try {
      auto plant = std::make_unique<ChainPlant<N>>(scenario_plant(sc, SerialChain<N>(sc.arm)));
      plant->reset(sc.q0, sc.qd0, 0.0);
      return py::cast(std::move(plant));
    } catch (const std::invalid_argument& e) {
      throw py::value_error(e.what());
    }
  }
};

}  // namespace

void bind_task(py::module_& m) {
  m.def("scenario_plant", [](const py::dict& spec) { return dispatch<PlantOp>(spec); }, py::arg("scenario"),
        "The true arm of a chain scenario as a ChainPlant (friction, payload events, substeps, initial state: "
        "what its closed loop integrates).");
  m.def("task_scenario_names", []() { return std::vector<std::string>{"panda_payload", "ur5_pose", "panda_identify"}; },
        "Names of the shipped task-space scenarios on chains (rac/task/scenarios.hpp, rac.scenarios registers them).");
  m.def("chain_scenario", &shipped_scenario, py::arg("name"),
        "A shipped chain scenario (rac/task/scenarios.hpp) as the dict rac.Scenario reads.");
  m.def("simulate_chain", [](const py::dict& spec) { return dispatch<SimulateOp>(spec); }, py::arg("scenario"),
        "Run the closed loop of a chain scenario dict in C++ (GIL released; Ctrl-C stops it); returns a dict of "
        "numpy arrays.");
  m.def("normalise_chain_scenario", [](const py::dict& spec) { return dispatch<NormaliseOp>(spec); },
        py::arg("scenario"), "The scenario dict validated and completed with every field the C++ run uses.");
  m.def("chain_initial_configuration", [](const py::dict& spec) { return dispatch<StartOp>(spec); },
        py::arg("spec"),
        "q0 by IK so that the tip starts at p_d(0) - e0 (and R_d(0) for a pose task), then the whole path walked "
        "by IK; ValueError naming the point that fails. spec: arm, task, path, e0, seed.");
  m.def("box_payload", [](double mass, py::handle com, py::handle sides) {
        if (!(std::isfinite(mass) && mass > 0.0)) throw py::value_error("mass must be finite and > 0 kg");
        const Eigen::Vector3d c = racpy::read_vec<3>(com, "com"), s = racpy::read_vec<3>(sides, "size");
        if (!(s.array() >= 0.0).all()) throw py::value_error("size must be >= 0 m per side");
        return out(box_payload(mass, c, s));
      }, py::arg("mass"), py::arg("com"), py::arg("size"),
      "10 parameters (tip frame, about its origin) of a solid box of the given mass [kg], centre of mass [m] and "
      "sides [m].");
  m.attr("TASK_LOOP_MAX_JOINTS") = kMaxJoints;
  bind_loop<kDynamicJoints, Position3>(m);
  bind_loop<kDynamicJoints, Pose6>(m);
  m.def("task_loop", [](py::handle scenario) -> py::object {
        if (PyUnicode_Check(scenario.ptr())) return dispatch<LoopOp>(shipped_scenario(scenario.cast<std::string>()));
        if (!py::isinstance<py::dict>(scenario))
          throw py::type_error("task_loop takes a shipped scenario's name or a scenario dict");
        return dispatch<LoopOp>(scenario.cast<py::dict>());
      }, py::arg("scenario"),
      "The controller, load identifier and reference of a chain scenario (a name or a dict), stepped from Python.");
  racpy::bind_task_study(m);
}

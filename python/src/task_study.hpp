// python/src/task_study.hpp: the study on the chain task scenarios (rac.study on
// panda_payload and ur5_pose), its C++ and its bindings. Included by bind_task.cpp only:
// the study's runs are the kDynamicJoints loops that bind_task.cpp instantiates for
// simulate_chain, so they are compiled once (issue 23: this block in bind_study.cpp
// instantiated both chain loops a second time and made that unit the slowest).
//   TaskStudySpec          the law and the conditions that make sense on a chain
//   task_study_scenario()  the scenario with them applied (pd_gravity: pd_gains_matched())
//   TaskStudyRun           ChainTaskSimulation with the spec's tip-position noise and stop flag
//   run_task_metrics_batch std::thread pool (run_batch of rac/batch.hpp), metrics only
//   bind_task_study(m)     study_task_run_metrics, study_task_simulate
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "rac/batch.hpp"
#include "rac/task/scenarios.hpp"
#include "support.hpp"
#include "task_log.hpp"

namespace py = pybind11;

namespace rac {

// ---------------------------------------------------------------------------------------
// The study on the chain task scenarios
// ---------------------------------------------------------------------------------------

/// One run of the study on a task scenario: the law and the conditions that make sense
/// on a chain. NaN means "the scenario's own value". Validated by validate()
/// (std::invalid_argument naming the field).
struct TaskStudySpec {
  std::string scenario = "panda_payload";  ///< panda_payload or ur5_pose
  Law law = Law::proposed;
  double duration = NAN;         ///< [s]
  double model_scale = 1.0;      ///< nominal masses and inertias x this, on top of the scenario's stated error
  double link_mass_scale = 1.0;  ///< true link masses and inertias x this (Monte Carlo draw); the nominal model is kept
  double payload_mass = NAN;     ///< payload mass [kg] (its inertia scaled with it); 0: no payload
  double payload_scale = 1.0;    ///< payload mass and inertia x this (Monte Carlo draw), after payload_mass
  double payload_time = NAN;     ///< when the payload is attached [s]
  double friction_scale = 1.0;   ///< true joint friction (the scenario's and the URDF's <dynamics>) x this
  double effort_scale = 1.0;     ///< torque limit tau_max = URDF effort x this
  double torque_limit = NAN;     ///< tau_max = min(tau_max, this) per joint [N m]
  double x_noise_std = 0.0;      ///< Gaussian noise on the measured tip position, per axis [m]
  double rate_hz = NAN;          ///< controller rate (controller.dt = 1 / rate) [Hz]
  double alpha = NAN;            ///< eq. (11) [1/s]
  double boundary_layer = NAN;   ///< eps of the robust boundary layer [rad/s]
  std::uint64_t seed = 1;        ///< noise seed

  void validate() const {
    auto need = [&](bool ok, const char* field, const std::string& rule) {
      if (!ok) throw std::invalid_argument(std::string("TaskStudySpec.") + field + " " + rule);
    };
    auto pos = [](double v) { return std::isfinite(v) && v > 0.0; };
    auto opt = [](double v, bool ok) { return std::isnan(v) || ok; };
    need(scenario == "panda_payload" || scenario == "ur5_pose", "scenario",
         "must be panda_payload or ur5_pose (got '" + scenario + "')");
    const int lw = static_cast<int>(law);
    need(lw >= 0 && lw <= 4, "law", "must be one of proposed, computed_torque, adaptive, robust, pd_gravity");
    need(opt(duration, pos(duration) && duration <= 1e5), "duration", "must be finite, > 0 and <= 1e5 s");
    need(pos(model_scale), "model_scale", "must be finite and > 0");
    need(pos(link_mass_scale), "link_mass_scale", "must be finite and > 0");
    need(opt(payload_mass, std::isfinite(payload_mass) && payload_mass >= 0.0), "payload_mass",
         "must be finite and >= 0 kg");
    need(std::isfinite(payload_scale) && payload_scale >= 0.0, "payload_scale", "must be finite and >= 0");
    need(opt(payload_time, std::isfinite(payload_time) && payload_time >= 0.0), "payload_time",
         "must be finite and >= 0 s");
    need(std::isfinite(friction_scale) && friction_scale >= 0.0, "friction_scale", "must be finite and >= 0");
    need(pos(effort_scale), "effort_scale", "must be finite and > 0");
    need(opt(torque_limit, pos(torque_limit)), "torque_limit", "must be finite and > 0 N m");
    need(std::isfinite(x_noise_std) && x_noise_std >= 0.0, "x_noise_std", "must be finite and >= 0 m");
    need(opt(rate_hz, pos(rate_hz) && rate_hz >= 1.0), "rate_hz", "must be finite and >= 1 Hz");
    need(opt(alpha, pos(alpha)), "alpha", "must be finite and > 0");
    need(opt(boundary_layer, pos(boundary_layer)), "boundary_layer", "must be finite and > 0");
  }
};

/// Task-space Kp, Kd of pd_gravity matched to the proposed law's linearised impedance
/// at q0 (the chain analogue of rac.study.pd_gains_matched): inside the boundary layer
/// the law acts like tau ~ K_eff Z_q, K_eff = K (K_matrix if K_full) + rho/eps I, with
/// Z_q = J^+ (alpha e + e_dot) along the task; in task space this is a damping
/// D = J^+T K_eff J^+ and a stiffness alpha D. Kd = diag(D), Kp = alpha Kd. J is the
/// task Jacobian of the nominal model (the kinematics are not uncertain; the masses
/// do not enter); K, rho, eps and alpha are the scenario's, set from the nominal model.
template <int N, template <class> class TaskT>
inline void pd_gains_matched(ChainTaskScenario<N, TaskT>& sc) {
  using Ctrl = typename ChainTaskScenario<N, TaskT>::Controller;
  constexpr int M = Ctrl::M;
  auto& c = sc.controller;
  ChainModel<N> model(SerialChain<N>(sc.arm).scaled(sc.nominal_scale), sc.unknown);
  const int n = sc.dof();
  model.update(sc.q0, JointVec<N>(JointVec<N>::Zero(n)));
  const Eigen::Matrix<double, M, N> J = model.tip_jacobian().template topRows<M>();
  const Eigen::Matrix<double, M, M> A = J * J.transpose();
  const Eigen::Matrix<double, N, M> Jp = J.transpose() * A.inverse();
  JointMat<N> K_eff = c.K_full ? JointMat<N>(c.K_matrix) : JointMat<N>(c.K.asDiagonal());
  if (c.robust_mode == RobustMode::boundary_layer) K_eff += (c.rho / c.boundary_layer) * JointMat<N>::Identity(n, n);
  const Eigen::Matrix<double, M, M> D = Jp.transpose() * K_eff * Jp;
  c.Kd = D.diagonal();
  c.Kp = c.alpha * c.Kd;
}

/// The one budget of a run's log (kDefaultMaxLogBytes, rac::Scenario::max_log_bytes' default, 4 GiB; Python's
/// ArmScenario.max_log_bytes): the ChainTaskLog of a run of `duration` at `dt` on `dof`
/// joints (t, q, qd, tau, p, p_d, e_p, e_o, P_hat, the identifier's payload, the status
/// word per row) must fit it; refused before anything is allocated (std::invalid_argument).
inline void check_task_log_budget(double duration, double dt, int dof, Unknown unknown, bool identify) {
  const double budget = kDefaultMaxLogBytes;
  const int P = unknown == Unknown::payload ? 10 : unknown == Unknown::all_links ? 10 * dof : 10 + dof - 1;
  const double row = 8.0 * (1 + 3 * dof + 12 + P + (identify ? 10 : 0)) + 4.0;
  const double rows = std::round(duration / dt) + 1.0;
  if (!(rows * row <= budget)) {
    char b[320];
    std::snprintf(b, sizeof b,
                  "TaskStudySpec.duration %.6g s at dt %.6g s asks for a log of %.6g rows x %.0f B = %.3g GiB, "
                  "above the %.3g GiB budget of a run's log (shorten the duration)",
                  duration, dt, rows, row, rows * row / 1073741824.0, budget / 1073741824.0);
    throw std::invalid_argument(b);
  }
}

/// The scenario `s.scenario` with the spec applied (validates the spec). The law's
/// gains: proposed, computed_torque, adaptive and robust keep every gain of the
/// scenario (set from the nominal model and the stated priors, scenarios.hpp);
/// pd_gravity gets pd_gains_matched() before the gain conditions (alpha,
/// boundary_layer) change anything, as in the two-link study.
template <class Sc>
inline Sc task_study_scenario(Sc sc, const TaskStudySpec& s) {
  s.validate();
  auto& c = sc.controller;
  c.law = s.law;
  sc.identify = false;  // the load identifier never acts on the torque: the study's metrics do not need it
  if (s.law == Law::pd_gravity) pd_gains_matched(sc);
  if (std::isfinite(s.duration)) sc.duration = s.duration;
  if (s.link_mass_scale != 1.0)
    for (auto& j : sc.arm.joints) j.inertia *= s.link_mass_scale;
  sc.nominal_scale *= s.model_scale / s.link_mass_scale;  // nominal = truth x this: the stated nominal x model_scale
  if (std::isfinite(s.payload_mass)) {
    const double m0 = sc.payload[0];
    if (s.payload_mass == 0.0) sc.payload_enabled = false;
    else if (m0 > 0.0) sc.payload *= s.payload_mass / m0;
    else throw std::invalid_argument("TaskStudySpec.payload_mass: scenario " + s.scenario + " has no payload to scale");
  }
  if (s.payload_scale == 0.0) sc.payload_enabled = false;
  else sc.payload *= s.payload_scale;
  if (std::isfinite(s.payload_time)) sc.payload_time = s.payload_time;
  if (s.friction_scale != 1.0) {
    sc.friction.viscous *= s.friction_scale;
    sc.friction.coulomb *= s.friction_scale;
    for (auto& j : sc.arm.joints) {
      j.damping *= s.friction_scale;
      j.friction *= s.friction_scale;
    }
  }
  if (s.effort_scale != 1.0 || std::isfinite(s.torque_limit)) {
    c.torque_limit = true;
    const SerialChain<Sc::Controller::N> urdf(sc.arm);
    c.tau_max = s.effort_scale * effort_or_default(urdf);
    if (std::isfinite(s.torque_limit)) c.tau_max = c.tau_max.cwiseMin(s.torque_limit);
  }
  if (std::isfinite(s.rate_hz)) c.dt = 1.0 / s.rate_hz;
  if (std::isfinite(s.alpha)) c.alpha = s.alpha;
  if (std::isfinite(s.boundary_layer)) c.boundary_layer = s.boundary_layer;
  sc.validate();
  check_task_log_budget(sc.duration, c.dt, sc.dof(), sc.unknown, sc.identify);
  return sc;
}

/// ChainTaskSimulation with the study's tip-position noise (x_noise_std > 0: the
/// controller reads p_true + N(0, x_noise_std^2 I), seeded by `seed`; the logged e_p,
/// e_o are the true errors) and its stop flag.
template <int N, template <class> class TaskT>
class TaskStudyRun {
 public:
  using Scenario = ChainTaskScenario<N, TaskT>;

  TaskStudyRun(const Scenario& sc, double x_noise_std, std::uint64_t seed) : sim_(with_noise(sc, x_noise_std, seed)) {}
  const ChainTaskLog& run(const std::atomic<bool>* stop = nullptr) noexcept { return sim_.run(stop); }
  const ChainTaskLog& log() const noexcept { return sim_.log(); }
  const Scenario& scenario() const noexcept { return sim_.scenario(); }
  const SerialChain<N>& truth() const noexcept { return sim_.truth(); }

 private:
  static Scenario with_noise(Scenario sc, double x_noise_std, std::uint64_t seed) {
    if (!(std::isfinite(x_noise_std) && x_noise_std >= 0.0))
      throw std::invalid_argument("TaskStudySpec.x_noise_std must be finite and >= 0 m");
    sc.sensor.x_noise_std = x_noise_std;
    sc.sensor.seed = seed;
    return sc;
  }
  ChainTaskSimulation<N, TaskT> sim_;
};

/// Thresholds of the task scenarios' claim (tests/cpp/test_task_scenarios.cpp).
struct TaskStudyOptions {
  double t_from_s = 1.0;            ///< errors counted from here [s]
  double recovery_window_s = 0.5;   ///< excluded after the payload event; recovery must be within it [s]
  double bound_mm = 1.0;            ///< |e_p| bound [mm]
  double bound_deg = 0.1;           ///< |e_o| bound (pose tasks) [deg]
  double chattering_max = 0.05;     ///< mean |dtau| per sample bound [N m]
};

/// The figures of one task-scenario run (rac::task_metrics) and the claim's verdicts.
struct TaskRunMetrics {
  TaskMetrics m;                 ///< max/RMS error, recovery, torque ratio, chattering
  double rms_e_outside_mm = NAN; ///< RMS |e_p| over the samples of max_e_mm (from t_from, outside the event window)
  double peak_tau_Nm = NAN;      ///< max |tau_i| over joints and time [N m]
  double payload_mass_end = NAN; ///< estimated payload mass at the end [kg] (P_hat[0])
  bool event = false;            ///< a payload event inside the run (attached at 0 < t <= the end)
  bool orientation = false;      ///< a pose task (e_o counted)
  bool diverged = false;
  double divergence_time_s = NAN;
  std::int64_t fault_samples = 0;
  std::uint32_t status_union = 0;
  double duration_s = 0.0;       ///< last logged t
  bool tracking_met = false;     ///< max_e_mm < bound (and max_e_deg < bound_deg for a pose task)
  bool recovery_met = false;     ///< recovery_s <= window (true without an event)
  bool torque_met = false;       ///< torque_ratio <= 1
  bool chattering_met = false;   ///< chattering <= chattering_max
  bool success = false;          ///< all four, not diverged, no fault sample
};

inline TaskRunMetrics task_run_metrics(const ChainTaskLog& L, const Eigen::Ref<const Eigen::VectorXd>& effort,
                                       double payload_time, bool payload_enabled, bool orientation,
                                       const TaskStudyOptions& o) {
  TaskRunMetrics r;
  const double dur = L.n ? L.t[L.n - 1] : 0.0;
  // A payload attached at t = 0 is part of the plant from the start (ur5_pose's tool),
  // not an event: no window is excluded and no recovery is asked for.
  r.event = payload_enabled && payload_time > 0.0 && payload_time <= dur;
  r.orientation = orientation;
  r.m = task_metrics(L, effort, o.t_from_s, r.event ? payload_time : -1.0, o.recovery_window_s, o.bound_mm);
  r.diverged = L.diverged;
  r.divergence_time_s = L.divergence_time;
  r.status_union = L.status_union;
  r.duration_s = dur;
  double pk = 0.0, ss = 0.0;
  std::size_t cnt = 0;
  for (std::size_t k = 0; k < L.n * static_cast<std::size_t>(L.dof); ++k) pk = std::max(pk, std::abs(L.tau[k]));
  for (std::size_t k = 0; k < L.n; ++k) {
    const double t = L.t[k];
    const bool in_event = r.event && t >= payload_time && t < payload_time + o.recovery_window_s;
    if (t < o.t_from_s || in_event) continue;
    const double* e = &L.e_p[3 * k];
    ss += 1e6 * (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
    ++cnt;
  }
  r.rms_e_outside_mm = cnt ? std::sqrt(ss / static_cast<double>(cnt)) : NAN;
  if (!cnt) r.m.max_e_mm = r.m.max_e_deg = NAN;  // no sample from t_from on (a run that ended early)
  r.peak_tau_Nm = L.n ? pk : NAN;
  for (std::size_t k = 0; k < L.n; ++k)
    if (status::is_fault(L.status[k])) ++r.fault_samples;
  if (L.n && L.num_parameters > 0) r.payload_mass_end = L.P_hat[static_cast<std::size_t>(L.num_parameters) * (L.n - 1)];
  r.tracking_met = r.m.max_e_mm < o.bound_mm && (!orientation || r.m.max_e_deg < o.bound_deg);
  r.recovery_met = !r.event || r.m.recovery_s <= o.recovery_window_s;
  r.torque_met = r.m.torque_ratio <= 1.0 + 1e-12;
  r.chattering_met = r.m.chattering <= o.chattering_max;
  r.success = !r.diverged && r.fault_samples == 0 && dur >= o.t_from_s && r.tracking_met && r.recovery_met &&
              r.torque_met && r.chattering_met;
  return r;
}

/// Run the scenario of spec `s` (ChainTaskSimulation, with the spec's tip-position
/// noise) and call f(log, scenario, truth). The stop flag is read at every period.
template <int N, template <class> class TaskT, class F>
inline void run_task_scenario(const ChainTaskScenario<N, TaskT>& sc, const TaskStudySpec& s,
                              const std::atomic<bool>* stop, F&& f) {
  TaskStudyRun<N, TaskT> run(sc, s.x_noise_std, s.seed);
  const ChainTaskLog& L = run.run(stop);
  f(L, run.scenario(), run.truth());
}

template <class F>
inline void with_task_study_run(const TaskStudySpec& s, const std::atomic<bool>* stop, F&& f) {
  s.validate();
  // the kDynamicJoints loop of every binding (python/src/bind_task.cpp): one instantiation per task
  if (s.scenario == "panda_payload")
    run_task_scenario(task_study_scenario(with_dynamic_joints(panda_payload_scenario()), s), s, stop, f);
  else
    run_task_scenario(task_study_scenario(with_dynamic_joints(ur5_pose_scenario()), s), s, stop, f);
}

/// Run one spec and return its metrics (the log is freed on return).
inline TaskRunMetrics run_task_metrics(const TaskStudySpec& s, const TaskStudyOptions& o,
                                       const std::atomic<bool>* stop = nullptr) {
  TaskRunMetrics r;
  with_task_study_run(s, stop, [&](const ChainTaskLog& L, const auto& sc, const auto& truth) {
    const Eigen::VectorXd eff = effort_or_default(truth);
    r = task_run_metrics(L, eff, sc.payload_time, sc.payload_enabled, sc.orientation_logged, o);
  });
  return r;
}

/// Run specs on a pool of `threads` std::threads; out[i] = metrics of specs[i] (run_batch).
inline void run_task_metrics_batch(const std::vector<TaskStudySpec>& specs, const TaskStudyOptions& o, int threads,
                                   std::vector<TaskRunMetrics>& out, std::atomic<std::size_t>* done = nullptr,
                                   std::atomic<bool>* stop = nullptr) {
  out.assign(specs.size(), TaskRunMetrics{});
  std::atomic<bool> own_stop{false};
  std::atomic<bool>& s = stop ? *stop : own_stop;
  run_batch(specs.size(), threads, s, [&](std::size_t i) { out[i] = run_task_metrics(specs[i], o, &s); }, done);
}

}  // namespace rac

namespace racpy {
namespace task_study_detail {
using namespace rac;

const char* const kSpecFields =
    "scenario, law, duration, model_scale, link_mass_scale, payload_mass, payload_scale, payload_time, "
    "friction_scale, effort_scale, torque_limit, x_noise_std, rate_hz, alpha, boundary_layer, seed";

/// A TaskStudySpec from a dict of its fields (None: the scenario's value); an unknown
/// key is a ValueError naming it, a bad value one naming the field.
inline TaskStudySpec spec_from(const py::handle& obj, const std::string& where) {
  if (!PyDict_Check(obj.ptr())) racpy::raise(PyExc_TypeError, where + " must be a dict; got " + racpy::describe(obj));
  TaskStudySpec s;
  for (auto item : py::reinterpret_borrow<py::dict>(obj)) {
    if (!PyUnicode_Check(item.first.ptr())) racpy::raise(PyExc_TypeError, where + " keys must be str");
    const std::string k = item.first.cast<std::string>();
    const py::handle v = item.second;
    const std::string name = where + "." + k;
    auto real = [&](double& f) { f = v.is_none() ? NAN : racpy::to_real(v, name); };
    if (k == "scenario") {
      if (!PyUnicode_Check(v.ptr())) racpy::raise(PyExc_TypeError, name + " must be a str; got " + racpy::describe(v));
      s.scenario = v.cast<std::string>();
    } else if (k == "law") s.law = racpy::to_enum<Law>(v, name);
    else if (k == "duration") real(s.duration);
    else if (k == "model_scale") real(s.model_scale);
    else if (k == "link_mass_scale") real(s.link_mass_scale);
    else if (k == "payload_mass") real(s.payload_mass);
    else if (k == "payload_scale") real(s.payload_scale);
    else if (k == "payload_time") real(s.payload_time);
    else if (k == "friction_scale") real(s.friction_scale);
    else if (k == "effort_scale") real(s.effort_scale);
    else if (k == "torque_limit") real(s.torque_limit);
    else if (k == "x_noise_std") real(s.x_noise_std);
    else if (k == "rate_hz") real(s.rate_hz);
    else if (k == "alpha") real(s.alpha);
    else if (k == "boundary_layer") real(s.boundary_layer);
    else if (k == "seed") s.seed = racpy::to_uint64(v, name);
    else racpy::raise(PyExc_ValueError, where + " has no field '" + k + "' (fields: " + kSpecFields + ")");
  }
  try {
    s.validate();
  } catch (const std::invalid_argument& e) {
    racpy::raise(PyExc_ValueError, where + ": " + e.what());
  }
  return s;
}

inline std::vector<TaskStudySpec> specs_from(const py::handle& seq, const std::string& fn) {
  if (PyUnicode_Check(seq.ptr()) || PyDict_Check(seq.ptr()) || !PySequence_Check(seq.ptr()))
    racpy::raise(PyExc_TypeError, fn + ": specs must be a sequence of dicts; got " + racpy::describe(seq));
  py::sequence sq = py::reinterpret_borrow<py::sequence>(seq);
  std::vector<TaskStudySpec> out;
  out.reserve(sq.size());
  for (std::size_t i = 0; i < sq.size(); ++i)
    out.push_back(spec_from(sq[i], fn + ": run " + std::to_string(i) + " of " + std::to_string(sq.size())));
  return out;
}

inline TaskStudyOptions options_from(const py::handle& t_from, const py::handle& window, const py::handle& bound_mm,
                              const py::handle& bound_deg, const py::handle& chattering_max) {
  TaskStudyOptions o;
  o.t_from_s = racpy::to_real(t_from, "t_from_s");
  o.recovery_window_s = racpy::to_real(window, "recovery_window_s");
  o.bound_mm = racpy::to_real(bound_mm, "bound_mm");
  o.bound_deg = racpy::to_real(bound_deg, "bound_deg");
  o.chattering_max = racpy::to_real(chattering_max, "chattering_max");
  return o;
}

/// The full log of one task-study run with what TaskResult needs (filled in a worker
/// thread; turned into a dict with the GIL by log_dict).
struct TaskRunLog {
  ChainTaskLog L;
  racpy::TaskLogInfo info;
  Eigen::VectorXd tau_max, Kp, Kd;
  TaskRunMetrics metrics;
};

inline py::dict metrics_dict(const TaskRunMetrics& r) {
  py::dict d;
  d["success"] = r.success;
  d["tracking_met"] = r.tracking_met;
  d["recovery_met"] = r.recovery_met;
  d["torque_met"] = r.torque_met;
  d["chattering_met"] = r.chattering_met;
  d["max_e_mm"] = r.m.max_e_mm;
  d["rms_e_outside_mm"] = r.rms_e_outside_mm;
  d["rms_e_mm"] = r.m.rms_e_mm;
  d["max_e_deg"] = r.orientation ? r.m.max_e_deg : NAN;
  d["max_e_after_event_mm"] = r.m.max_e_after_event_mm;
  d["recovery_s"] = r.m.recovery_s;
  d["torque_ratio"] = r.m.torque_ratio;
  d["peak_tau_Nm"] = r.peak_tau_Nm;
  d["chattering_Nm"] = r.m.chattering;
  d["payload_mass_end_kg"] = r.payload_mass_end;
  d["event"] = r.event;
  d["diverged"] = r.diverged;
  d["divergence_time_s"] = r.divergence_time_s;
  d["fault_samples"] = r.fault_samples;
  d["status_union"] = r.status_union;
  d["duration_s"] = r.duration_s;
  return d;
}

inline py::dict log_dict(const TaskRunLog& g) {
  py::dict d = racpy::task_log_dict(g.L, g.info);
  d["tau_max"] = racpy::out(g.tau_max);
  d["Kp"] = racpy::out(g.Kp);
  d["Kd"] = racpy::out(g.Kd);
  d["study_metrics"] = metrics_dict(g.metrics);
  return d;
}

}  // namespace task_study_detail

/// Register study_task_run_metrics and study_task_simulate on `m`.
inline void bind_task_study(py::module_& m) {
  using namespace rac;
  using namespace task_study_detail;
  m.def(
      "study_task_run_metrics",
      [](const py::handle& specs_, const py::handle& threads_, const py::handle& t_from_s,
         const py::handle& recovery_window_s, const py::handle& bound_mm, const py::handle& bound_deg,
         const py::handle& chattering_max, const py::object& progress) {
        const std::vector<TaskStudySpec> specs = specs_from(specs_, "study_task_run_metrics");
        const int threads = static_cast<int>(racpy::to_integer(threads_, "threads", 1, 4096));
        const TaskStudyOptions o = options_from(t_from_s, recovery_window_s, bound_mm, bound_deg, chattering_max);
        if (!progress.is_none() && !PyCallable_Check(progress.ptr()))
          racpy::raise(PyExc_TypeError, "progress must be callable or None; got " + racpy::describe(progress));
        std::vector<TaskRunMetrics> out;
        racpy::watch([&](std::atomic<bool>& stop, std::atomic<std::size_t>& done) {
          run_task_metrics_batch(specs, o, threads, out, &done, &stop);
        }, specs.size(), progress, "study_task_run_metrics:");
        using R = TaskRunMetrics;
        py::dict d;
        d["success"] = racpy::column<bool>(out, [](const R& r) { return r.success; });
        d["tracking_met"] = racpy::column<bool>(out, [](const R& r) { return r.tracking_met; });
        d["recovery_met"] = racpy::column<bool>(out, [](const R& r) { return r.recovery_met; });
        d["torque_met"] = racpy::column<bool>(out, [](const R& r) { return r.torque_met; });
        d["chattering_met"] = racpy::column<bool>(out, [](const R& r) { return r.chattering_met; });
        d["max_e_mm"] = racpy::column<double>(out, [](const R& r) { return r.m.max_e_mm; });
        d["rms_e_outside_mm"] = racpy::column<double>(out, [](const R& r) { return r.rms_e_outside_mm; });
        d["rms_e_mm"] = racpy::column<double>(out, [](const R& r) { return r.m.rms_e_mm; });
        d["max_e_deg"] = racpy::column<double>(out, [](const R& r) { return r.orientation ? r.m.max_e_deg : NAN; });
        d["max_e_after_event_mm"] = racpy::column<double>(out, [](const R& r) { return r.m.max_e_after_event_mm; });
        d["recovery_s"] = racpy::column<double>(out, [](const R& r) { return r.m.recovery_s; });
        d["torque_ratio"] = racpy::column<double>(out, [](const R& r) { return r.m.torque_ratio; });
        d["peak_tau_Nm"] = racpy::column<double>(out, [](const R& r) { return r.peak_tau_Nm; });
        d["chattering_Nm"] = racpy::column<double>(out, [](const R& r) { return r.m.chattering; });
        d["payload_mass_end_kg"] = racpy::column<double>(out, [](const R& r) { return r.payload_mass_end; });
        d["event"] = racpy::column<bool>(out, [](const R& r) { return r.event; });
        d["diverged"] = racpy::column<bool>(out, [](const R& r) { return r.diverged; });
        d["divergence_time_s"] = racpy::column<double>(out, [](const R& r) { return r.divergence_time_s; });
        d["fault_samples"] = racpy::column<std::int64_t>(out, [](const R& r) { return r.fault_samples; });
        d["status_union"] = racpy::column<std::uint32_t>(out, [](const R& r) { return r.status_union; });
        d["duration_s"] = racpy::column<double>(out, [](const R& r) { return r.duration_s; });
        return d;
      },
      py::arg("specs"), py::arg("threads") = 2, py::arg("t_from_s") = 1.0, py::arg("recovery_window_s") = 0.5,
      py::arg("bound_mm") = 1.0, py::arg("bound_deg") = 0.1, py::arg("chattering_max") = 0.05,
      py::arg("progress") = py::none(),
      "Run task-scenario specs (dicts of TaskStudySpec fields: scenario, law, conditions) on a std::thread pool "
      "(GIL released) keeping only the claim's metrics (python/src/task_study.hpp: TaskStudySpec, task_run_metrics); returns a dict of numpy columns.");

  m.def(
      "study_task_simulate",
      [](const py::handle& specs_, const py::handle& threads_, const py::handle& t_from_s,
         const py::handle& recovery_window_s, const py::handle& bound_mm, const py::handle& bound_deg,
         const py::handle& chattering_max, const py::object& progress) {
        const std::vector<TaskStudySpec> specs = specs_from(specs_, "study_task_simulate");
        const int threads = static_cast<int>(racpy::to_integer(threads_, "threads", 1, 4096));
        const TaskStudyOptions o = options_from(t_from_s, recovery_window_s, bound_mm, bound_deg, chattering_max);
        if (!progress.is_none() && !PyCallable_Check(progress.ptr()))
          racpy::raise(PyExc_TypeError, "progress must be callable or None; got " + racpy::describe(progress));
        std::vector<TaskRunLog> logs(specs.size());
        racpy::watch([&](std::atomic<bool>& stop, std::atomic<std::size_t>& done) {
          run_batch(specs.size(), threads, stop, [&](std::size_t i) {
            with_task_study_run(specs[i], &stop, [&](const ChainTaskLog& L, const auto& sc, const auto& truth) {
              TaskRunLog& g = logs[i];
              g.L = L;
              g.info = racpy::task_log_info(sc, truth);
              g.tau_max = sc.controller.tau_max;
              g.Kp = sc.controller.Kp;
              g.Kd = sc.controller.Kd;
              g.metrics = task_run_metrics(g.L, g.info.effort, sc.payload_time, sc.payload_enabled,
                                           sc.orientation_logged, o);
            });
          }, &done);
        }, specs.size(), progress, "study_task_simulate:");
        py::list out;
        for (const TaskRunLog& g : logs) out.append(log_dict(g));
        return out;
      },
      py::arg("specs"), py::arg("threads") = 2, py::arg("t_from_s") = 1.0, py::arg("recovery_window_s") = 0.5,
      py::arg("bound_mm") = 1.0, py::arg("bound_deg") = 0.1, py::arg("chattering_max") = 0.05,
      py::arg("progress") = py::none(),
      "The runs of study_task_run_metrics with their full logs: a list of dicts with the arrays of "
      "simulate_task (rac.task_scenarios.TaskResult.from_core), the gains Kp, Kd, tau_max used and the "
      "metrics (study_metrics).");
}

}  // namespace racpy

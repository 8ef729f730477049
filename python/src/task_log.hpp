// python/src/task_log.hpp: one chain task run (rac::ChainTaskLog) as the dict that
// rac.task_scenarios.TaskResult.from_core reads, for every binding that returns one
// (simulate_task, the study's study_task_simulate). Two steps, because the study runs
// in worker threads without the GIL: task_log_info() (plain C++, any thread) keeps what
// the dict needs of the scenario; task_log_dict() (with the GIL) builds the dict.
#pragma once

#include <cmath>
#include <string>

#include <Eigen/Core>

#include "arrays.hpp"
#include "rac/task/scenarios.hpp"  // ChainTaskLog, effort_or_default

namespace racpy {

/// What a result needs of its scenario besides the log.
struct TaskLogInfo {
  std::string name, task, unknown;
  int dof = 0, law = 0;
  bool identified = false;
  Eigen::VectorXd effort, payload_true;
  double payload_time = -1.0, nominal_scale = 1.0;
  /// The sensor's estimators as the run used them (derived ones resolved: rac/sensor.hpp).
  std::string estimator = "filter";
  double velocity_cutoff = 0.0, position_crossover = 0.0, x_time_constant = 0.0;
  Eigen::VectorXd observer_intensity;  ///< per joint (zeros: no observer; empty: not known)
};

inline const char* unknown_name(rac::Unknown u) {
  switch (u) {
    case rac::Unknown::payload: return "payload";
    case rac::Unknown::all_links: return "all_links";
    default: return "payload_and_link_scales";
  }
}

template <int N, template <class> class TaskT>
TaskLogInfo task_log_info(const rac::ChainTaskScenario<N, TaskT>& sc, const rac::SerialChain<N>& truth) {
  TaskLogInfo g;
  g.name = sc.name;
  g.task = TaskT<rac::ChainModel<N>>::name;
  g.unknown = unknown_name(sc.unknown);
  g.dof = truth.dof();
  g.law = static_cast<int>(sc.controller.law);
  g.identified = sc.identify;
  g.effort = rac::effort_or_default(truth);
  g.payload_true = sc.payload_enabled ? rac::Params10(sc.payload) : rac::Params10(rac::Params10::Zero());
  g.payload_time = sc.payload_enabled ? sc.payload_time : -1.0;
  g.nominal_scale = sc.nominal_scale;
  const rac::JointSensor& s = sc.sensor;
  g.estimator = s.estimator == rac::JointEstimator::observer ? "observer" : "filter";
  auto resolved = [](double v) { return std::isnan(v) ? 0.0 : v; };
  g.velocity_cutoff = resolved(s.velocity_cutoff);
  g.position_crossover = resolved(s.position_crossover);
  g.x_time_constant = resolved(s.x_time_constant);
  return g;
}

/// The rows 0..L.n-1 of every signal and the run's outcome flags.
inline py::dict task_log_dict(const rac::ChainTaskLog& L, const TaskLogInfo& g) {
  const std::size_t n = L.n, N = static_cast<std::size_t>(g.dof), P = static_cast<std::size_t>(L.num_parameters);
  py::dict d;
  d["name"] = g.name;
  d["dof"] = g.dof;
  d["task"] = g.task;
  d["t"] = vector_array(L.t, n);
  d["q"] = rows_array(L.q, n, N);
  d["qd"] = rows_array(L.qd, n, N);
  d["tau"] = rows_array(L.tau, n, N);
  d["p"] = rows_array(L.p, n, 3);
  d["p_d"] = rows_array(L.p_d, n, 3);
  d["e_p"] = rows_array(L.e_p, n, 3);
  d["e_o"] = rows_array(L.e_o, n, 3);
  d["P_hat"] = rows_array(L.P_hat, n, P);
  d["payload_id"] = rows_array(L.payload_id, g.identified ? n : 0, 10);
  d["load_events"] = vector_array(L.load_events, L.load_events.size());
  d["identified"] = g.identified;
  d["status"] = vector_array(L.status, n);
  d["effort"] = out(g.effort);
  d["payload_true"] = out(g.payload_true);
  d["payload_time"] = g.payload_time;
  d["diverged"] = L.diverged;
  d["divergence_time"] = L.divergence_time;
  d["status_union"] = L.status_union;
  d["prior_exceeded_time"] = L.prior_exceeded_time;
  d["identifier_faulted"] = L.identifier_faulted;
  d["identifier_stale"] = L.identifier_stale;
  d["dt"] = L.dt;
  d["law"] = g.law;
  d["nominal_scale"] = g.nominal_scale;
  d["unknown"] = g.unknown;
  d["estimator"] = g.estimator;
  d["velocity_cutoff"] = g.velocity_cutoff;
  d["position_crossover"] = g.position_crossover;
  d["observer_intensity"] = out(g.observer_intensity);
  d["x_time_constant"] = g.x_time_constant;
  return d;
}

}  // namespace racpy

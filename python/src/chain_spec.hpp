// python/src/chain_spec.hpp: a chain task scenario (rac::ChainTaskScenario) as plain
// data and back: the dict that rac.Scenario (python/rac/arm_scenario.py) writes for a
// run on any serial arm, and reads from the shipped C++ factories. Every field of the
// scenario, the controller's configuration and the load identifier's is here once;
// values are checked by the C++ validate() of each part (std::invalid_argument ->
// ValueError naming the field) before anything runs.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cmath>
#include <limits>
#include <string>

#include "convert.hpp"
#include "rac/task/scenarios.hpp"

namespace racpy {

namespace spec_detail {

template <class E>
struct EnumNames;
template <>
struct EnumNames<rac::Law> {
  static constexpr const char* names[] = {"proposed", "computed_torque", "adaptive", "robust", "pd_gravity"};
};
template <>
struct EnumNames<rac::RhoMode> {
  static constexpr const char* names[] = {"constant", "bound"};
};
template <>
struct EnumNames<rac::RobustMode> {
  static constexpr const char* names[] = {"discontinuous", "boundary_layer"};
};
template <>
struct EnumNames<rac::FaultPolicy> {
  static constexpr const char* names[] = {"nominal_gravity", "gravity", "hold"};
};
template <>
struct EnumNames<rac::Unknown> {
  static constexpr const char* names[] = {"payload", "all_links", "payload_and_link_scales"};
};
template <>
struct EnumNames<rac::VelocitySource> {
  static constexpr const char* names[] = {"measured", "difference"};
};
template <>
struct EnumNames<rac::JointEstimator> {
  static constexpr const char* names[] = {"auto", "filter", "observer"};
};

template <>
struct EnumNames<rac::Estimator> {
  static constexpr const char* names[] = {"gradient", "composite"};
};
template <>
struct EnumNames<rac::adaptation::GainUpdate> {
  static constexpr const char* names[] = {"constant", "bounded_forgetting"};
};
template <>
struct EnumNames<rac::adaptation::Leakage> {
  static constexpr const char* names[] = {"none", "sigma", "e_modification"};
};

template <class E>
const char* enum_name(E e) {
  return EnumNames<E>::names[static_cast<int>(e)];
}

template <class E>
E enum_of(const py::dict& d, const char* key, E fallback, const std::string& where) {
  if (!d.contains(key)) return fallback;
  std::string s;
  try {
    s = py::cast<std::string>(d[key]);
  } catch (const py::cast_error&) {
    throw py::type_error(where + "." + key + " must be a string");
  }
  const auto& names = EnumNames<E>::names;
  std::string all;
  for (std::size_t i = 0; i < std::size(names); ++i) {
    if (s == names[i]) return static_cast<E>(i);
    all += (i ? ", " : "") + std::string(names[i]);
  }
  throw py::value_error(where + "." + key + " must be one of " + all + " (got '" + s + "')");
}

inline bool get_bool(const py::dict& d, const char* key, bool fallback, const std::string& where) {
  return d.contains(key) ? to_bool(d[key], where + "." + key) : fallback;
}

inline int get_int(const py::dict& d, const char* key, int fallback, const std::string& where) {
  return d.contains(key) ? static_cast<int>(to_integer(d[key], where + "." + key, -2147483647LL, 2147483647LL))
                         : fallback;
}

inline double get_real(const py::dict& d, const char* key, double fallback, const std::string& where) {
  return d.contains(key) ? to_real(d[key], where + "." + key) : fallback;
}

inline py::dict get_dict(const py::dict& d, const char* key, const std::string& where) {
  if (!d.contains(key)) return py::dict();
  if (!py::isinstance<py::dict>(d[key])) throw py::type_error(where + "." + key + " must be a table (dict)");
  return d[key].cast<py::dict>();
}

template <class V>
void read_into(const py::dict& d, const char* key, V& v, Eigen::Index n, const std::string& where) {
  if (d.contains(key)) v = read_vector<V>(d[key], where + "." + key, n);
}
template <class Mt>
void read_into(const py::dict& d, const char* key, Mt& m, Eigen::Index r, Eigen::Index c, const std::string& where) {
  if (d.contains(key)) m = read_matrix<Mt>(d[key], where + "." + key, r, c);
}

}  // namespace spec_detail

/// The controller's configuration as a dict (every field a chain scenario can set).
template <class Config>
py::dict controller_to_dict(const Config& c) {
  using spec_detail::enum_name;
  py::dict d;
  d["law"] = enum_name(c.law);
  d["alpha"] = c.alpha;
  d["K"] = out(c.K);
  d["K_full"] = c.K_full;
  d["K_matrix"] = out_mat(c.K_matrix);
  d["rho_mode"] = enum_name(c.rho_mode);
  d["rho"] = c.rho;
  d["xi_f0"] = c.xi_f0;
  d["xi_f1"] = c.xi_f1;
  d["xi_t"] = c.xi_t;
  d["robust_mode"] = enum_name(c.robust_mode);
  d["boundary_layer"] = c.boundary_layer;
  d["Gamma"] = out_mat(c.Gamma);
  d["P_hat0"] = out(c.P_hat0);
  d["projection"] = c.projection;
  d["P_min"] = out(c.P_min);
  d["P_max"] = out(c.P_max);
  d["torque_limit"] = c.torque_limit;
  d["tau_max"] = out(c.tau_max);
  d["freeze_adaptation_when_saturated"] = c.freeze_adaptation_when_saturated;
  d["dt"] = c.dt;
  d["singular_threshold"] = c.singular_threshold;
  d["damping"] = c.damping;
  d["input_limit"] = c.input_limit;
  d["Kp"] = out(c.Kp);
  d["Kd"] = out(c.Kd);
  d["fault_policy"] = enum_name(c.fault_policy);
  d["fault_damping"] = out(c.fault_damping);
  d["fault_hold_time"] = c.fault_hold_time;
  d["posture_gain"] = c.posture_gain;
  d["q_posture"] = out(c.q_posture);
  d["posture_amplitude"] = out(c.posture_amplitude);
  d["posture_omega"] = out(c.posture_omega);
  d["posture_phase"] = out(c.posture_phase);
  d["estimator"] = enum_name(c.estimator);
  d["prediction_bandwidth"] = c.prediction_bandwidth;
  d["prediction_gain"] = c.prediction_gain;
  d["prediction_normalisation"] = c.prediction_normalisation;
  d["gain_update"] = enum_name(c.gain_update);
  d["forgetting"] = c.forgetting;
  d["gain_bound"] = c.gain_bound;
  d["dead_zone"] = c.dead_zone;
  d["leakage"] = enum_name(c.leakage);
  d["leakage_gain"] = c.leakage_gain;
  d["Gamma_joint"] = out(c.Gamma_joint);
  d["joint_max"] = out(c.joint_max);
  d["coulomb_velocity"] = c.coulomb_velocity;
  d["prediction_gate_velocity"] = c.prediction_gate_velocity;
  return d;
}

/// Fields of `d` over `c` (n joints, P parameters, M task dimensions); absent keys keep c's value.
template <class Config>
void controller_from_dict(const py::dict& d, Config& c, int n, int P, int M, const std::string& w) {
  using namespace spec_detail;
  c.law = enum_of(d, "law", c.law, w);
  c.alpha = get_real(d, "alpha", c.alpha, w);
  read_into(d, "K", c.K, n, w);
  c.K_full = get_bool(d, "K_full", c.K_full, w);
  read_into(d, "K_matrix", c.K_matrix, n, n, w);
  c.rho_mode = enum_of(d, "rho_mode", c.rho_mode, w);
  c.rho = get_real(d, "rho", c.rho, w);
  c.xi_f0 = get_real(d, "xi_f0", c.xi_f0, w);
  c.xi_f1 = get_real(d, "xi_f1", c.xi_f1, w);
  c.xi_t = get_real(d, "xi_t", c.xi_t, w);
  c.robust_mode = enum_of(d, "robust_mode", c.robust_mode, w);
  c.boundary_layer = get_real(d, "boundary_layer", c.boundary_layer, w);
  read_into(d, "Gamma", c.Gamma, P, P, w);
  read_into(d, "P_hat0", c.P_hat0, P, w);
  c.projection = get_bool(d, "projection", c.projection, w);
  read_into(d, "P_min", c.P_min, P, w);
  read_into(d, "P_max", c.P_max, P, w);
  c.torque_limit = get_bool(d, "torque_limit", c.torque_limit, w);
  read_into(d, "tau_max", c.tau_max, n, w);
  c.freeze_adaptation_when_saturated =
      get_bool(d, "freeze_adaptation_when_saturated", c.freeze_adaptation_when_saturated, w);
  c.dt = get_real(d, "dt", c.dt, w);
  c.singular_threshold = get_real(d, "singular_threshold", c.singular_threshold, w);
  c.damping = get_real(d, "damping", c.damping, w);
  c.input_limit = get_real(d, "input_limit", c.input_limit, w);
  read_into(d, "Kp", c.Kp, M, w);
  read_into(d, "Kd", c.Kd, M, w);
  c.fault_policy = enum_of(d, "fault_policy", c.fault_policy, w);
  read_into(d, "fault_damping", c.fault_damping, n, w);
  c.fault_hold_time = get_real(d, "fault_hold_time", c.fault_hold_time, w);
  c.posture_gain = get_real(d, "posture_gain", c.posture_gain, w);
  read_into(d, "q_posture", c.q_posture, n, w);
  read_into(d, "posture_amplitude", c.posture_amplitude, n, w);
  read_into(d, "posture_omega", c.posture_omega, n, w);
  read_into(d, "posture_phase", c.posture_phase, n, w);
  c.estimator = enum_of(d, "estimator", c.estimator, w);
  c.prediction_bandwidth = get_real(d, "prediction_bandwidth", c.prediction_bandwidth, w);
  c.prediction_gain = get_real(d, "prediction_gain", c.prediction_gain, w);
  c.prediction_normalisation = get_real(d, "prediction_normalisation", c.prediction_normalisation, w);
  c.gain_update = enum_of(d, "gain_update", c.gain_update, w);
  c.forgetting = get_real(d, "forgetting", c.forgetting, w);
  c.gain_bound = get_real(d, "gain_bound", c.gain_bound, w);
  c.dead_zone = get_real(d, "dead_zone", c.dead_zone, w);
  c.leakage = enum_of(d, "leakage", c.leakage, w);
  c.leakage_gain = get_real(d, "leakage_gain", c.leakage_gain, w);
  read_into(d, "Gamma_joint", c.Gamma_joint, 3 * n, w);
  read_into(d, "joint_max", c.joint_max, 3 * n, w);
  c.coulomb_velocity = get_real(d, "coulomb_velocity", c.coulomb_velocity, w);
  c.prediction_gate_velocity = get_real(d, "prediction_gate_velocity", c.prediction_gate_velocity, w);
}

inline py::dict path_to_dict(const rac::TaskPath& p) {
  py::dict d;
  d["centre"] = out(p.centre);
  d["radius"] = p.radius;
  d["omega"] = p.omega;
  d["phase"] = p.phase;
  d["normal"] = out(p.normal);
  d["R0"] = out_mat(p.R0);
  d["axis"] = out(p.axis);
  d["amplitude"] = p.amplitude;
  d["omega_o"] = p.omega_o;
  return d;
}

inline rac::TaskPath path_from_dict(const py::dict& d, const std::string& w) {
  using namespace spec_detail;
  rac::TaskPath p;
  if (d.contains("centre")) p.centre = read_vec<3>(d["centre"], w + ".centre");
  p.radius = get_real(d, "radius", p.radius, w);
  p.omega = get_real(d, "omega", p.omega, w);
  p.phase = get_real(d, "phase", p.phase, w);
  if (d.contains("normal")) p.normal = read_vec<3>(d["normal"], w + ".normal");
  read_into(d, "R0", p.R0, 3, 3, w);
  if (d.contains("axis")) p.axis = read_vec<3>(d["axis"], w + ".axis");
  p.amplitude = get_real(d, "amplitude", p.amplitude, w);
  p.omega_o = get_real(d, "omega_o", p.omega_o, w);
  p.validate(w);
  return p;
}

inline py::dict identifier_to_dict(const rac::adaptation::LoadIdentifierConfig& c) {
  py::dict d;
  d["dt"] = c.dt;
  d["decimation"] = c.decimation;
  d["scale_sigma"] = c.scale_sigma;
  d["viscous_sigma"] = c.viscous_sigma;
  d["coulomb_sigma"] = c.coulomb_sigma;
  d["payload_mass_sigma"] = c.payload_mass_sigma;
  d["payload_com_sigma"] = c.payload_com_sigma;
  d["payload_inertia_sigma"] = c.payload_inertia_sigma;
  d["torque_sigma"] = c.torque_sigma;
  d["start_unloaded"] = c.start_unloaded;
  d["arm_time"] = c.arm_time;
  d["detect_factor"] = c.detect_factor;
  d["detect_samples"] = c.detect_samples;
  d["noise_time"] = c.noise_time;
  d["confirm_time"] = c.confirm_time;
  d["confirm_mass"] = c.confirm_mass;
  d["mass_lo"] = c.payload_prior.mass_lo;
  d["mass_hi"] = c.payload_prior.mass_hi;
  d["com_lo"] = out(c.payload_prior.com_lo);
  d["com_hi"] = out(c.payload_prior.com_hi);
  return d;
}

inline rac::adaptation::LoadIdentifierConfig identifier_from_dict(const py::dict& d, const std::string& w) {
  using namespace spec_detail;
  rac::adaptation::LoadIdentifierConfig c;
  c.dt = get_real(d, "dt", c.dt, w);
  c.decimation = get_int(d, "decimation", c.decimation, w);
  c.scale_sigma = get_real(d, "scale_sigma", c.scale_sigma, w);
  c.viscous_sigma = get_real(d, "viscous_sigma", c.viscous_sigma, w);
  c.coulomb_sigma = get_real(d, "coulomb_sigma", c.coulomb_sigma, w);
  c.payload_mass_sigma = get_real(d, "payload_mass_sigma", c.payload_mass_sigma, w);
  c.payload_com_sigma = get_real(d, "payload_com_sigma", c.payload_com_sigma, w);
  c.payload_inertia_sigma = get_real(d, "payload_inertia_sigma", c.payload_inertia_sigma, w);
  c.torque_sigma = get_real(d, "torque_sigma", c.torque_sigma, w);
  c.start_unloaded = get_bool(d, "start_unloaded", c.start_unloaded, w);
  c.arm_time = get_real(d, "arm_time", c.arm_time, w);
  c.detect_factor = get_real(d, "detect_factor", c.detect_factor, w);
  c.detect_samples = get_int(d, "detect_samples", c.detect_samples, w);
  c.noise_time = get_real(d, "noise_time", c.noise_time, w);
  c.confirm_time = get_real(d, "confirm_time", c.confirm_time, w);
  c.confirm_mass = get_real(d, "confirm_mass", c.confirm_mass, w);
  c.payload_prior.mass_lo = get_real(d, "mass_lo", c.payload_prior.mass_lo, w);
  c.payload_prior.mass_hi = get_real(d, "mass_hi", c.payload_prior.mass_hi, w);
  if (d.contains("com_lo")) c.payload_prior.com_lo = read_vec<3>(d["com_lo"], w + ".com_lo");
  if (d.contains("com_hi")) c.payload_prior.com_hi = read_vec<3>(d["com_hi"], w + ".com_hi");
  return c;
}

/// The sensor (rac/sensor.hpp) as a dict: the derived estimator parameters (NaN) as None.
inline py::dict sensor_to_dict(const rac::JointSensor& s) {
  using namespace spec_detail;
  auto derived = [](double v) -> py::object { return std::isnan(v) ? py::object(py::none()) : py::float_(v); };
  py::dict d;
  d["q_noise_std"] = s.q_noise_std;
  d["qd_noise_std"] = s.qd_noise_std;
  d["encoder_resolution"] = s.encoder_resolution;
  d["velocity"] = enum_name(s.velocity);
  d["velocity_cutoff"] = derived(s.velocity_cutoff);
  d["position_crossover"] = derived(s.position_crossover);
  d["estimator"] = enum_name(s.estimator);
  d["observer_intensity"] = derived(s.observer_intensity);
  d["x_noise_std"] = s.x_noise_std;
  d["x_time_constant"] = derived(s.x_time_constant);
  d["delay_samples"] = s.delay_samples;
  d["seed"] = static_cast<unsigned long long>(s.seed);
  d["dropout_start"] = s.dropout_start;
  d["dropout_duration"] = s.dropout_duration;
  d["dropout_joints"] = s.dropout_joints;
  return d;
}

/// The fields of `d` present into `s` (None for velocity_cutoff, position_crossover,
/// observer_intensity, x_time_constant: derived from the noise).
inline void sensor_from_dict(const py::dict& d, rac::JointSensor& s, const std::string& w) {
  using namespace spec_detail;
  auto derived = [&](const char* key, double fallback) {
    if (!d.contains(key)) return fallback;
    if (d[key].is_none()) return std::numeric_limits<double>::quiet_NaN();
    return to_real(d[key], w + "." + key);
  };
  s.q_noise_std = get_real(d, "q_noise_std", s.q_noise_std, w);
  s.qd_noise_std = get_real(d, "qd_noise_std", s.qd_noise_std, w);
  s.encoder_resolution = get_real(d, "encoder_resolution", s.encoder_resolution, w);
  s.velocity = enum_of(d, "velocity", s.velocity, w);
  s.velocity_cutoff = derived("velocity_cutoff", s.velocity_cutoff);
  s.position_crossover = derived("position_crossover", s.position_crossover);
  s.estimator = enum_of(d, "estimator", s.estimator, w);
  s.observer_intensity = derived("observer_intensity", s.observer_intensity);
  s.x_noise_std = get_real(d, "x_noise_std", s.x_noise_std, w);
  s.x_time_constant = derived("x_time_constant", s.x_time_constant);
  s.delay_samples = get_int(d, "delay_samples", s.delay_samples, w);
  if (d.contains("seed")) s.seed = to_uint64(d["seed"], w + ".seed");
  s.dropout_start = get_real(d, "dropout_start", s.dropout_start, w);
  s.dropout_duration = get_real(d, "dropout_duration", s.dropout_duration, w);
  s.dropout_joints = get_bool(d, "dropout_joints", s.dropout_joints, w);
}

/// The whole scenario as a dict (the layout rac.Scenario reads).
template <int N, template <class> class TaskT>
py::dict scenario_to_dict(const rac::ChainTaskScenario<N, TaskT>& sc) {
  py::dict d;
  d["name"] = sc.name;
  d["task"] = TaskT<rac::ChainModel<N>>::name;
  d["arm"] = description_to_dict(sc.arm);
  d["nominal_scale"] = sc.nominal_scale;
  d["nominal_arm"] = sc.nominal_arm ? py::object(description_to_dict(*sc.nominal_arm)) : py::object(py::none());
  d["unknown"] = spec_detail::enum_name(sc.unknown);
  d["controller"] = controller_to_dict(sc.controller);
  d["path"] = path_to_dict(sc.path);
  d["q0"] = out(sc.q0);
  d["qd0"] = out(sc.qd0);
  py::dict f;
  f["viscous"] = out(sc.friction.viscous);
  f["coulomb"] = out(sc.friction.coulomb);
  f["eps"] = sc.friction.eps;
  d["friction"] = f;
  py::dict p;
  p["enabled"] = sc.payload_enabled;
  p["time"] = sc.payload_time;
  p["release_time"] = sc.payload_release_time;
  p["parameters"] = out(sc.payload);
  d["payload"] = p;
  d["duration"] = sc.duration;
  d["substeps"] = sc.substeps;
  d["max_joint_speed"] = sc.max_joint_speed;
  d["orientation_logged"] = sc.orientation_logged;
  d["identify"] = sc.identify;
  d["identifier"] = identifier_to_dict(sc.identifier);
  d["sensor"] = sensor_to_dict(sc.sensor);
  return d;
}

/// A scenario from a dict (absent keys: the C++ defaults); validated. ValueError or
/// TypeError naming the field on bad input.
template <int N, template <class> class TaskT>
rac::ChainTaskScenario<N, TaskT> scenario_from_dict(const py::dict& d) {
  using namespace spec_detail;
  using Sc = rac::ChainTaskScenario<N, TaskT>;
  const std::string w = "scenario";
  Sc sc;
  if (d.contains("name")) sc.name = py::str(d["name"]);
  if (!d.contains("arm") || !py::isinstance<py::dict>(d["arm"])) throw py::value_error(w + ".arm is missing");
  sc.arm = description_from_dict(d["arm"].cast<py::dict>());
  const int n = static_cast<int>(sc.arm.joints.size());
  if (N != rac::kDynamicJoints && n != N)
    throw py::value_error(w + ".arm has " + std::to_string(n) + " joints, this loop " + std::to_string(N));
  if (n < 1 || n > rac::kMaxJoints)
    throw py::value_error(w + ".arm has " + std::to_string(n) + " moving joints; rac supports 1 to " +
                          std::to_string(rac::kMaxJoints));
  sc.nominal_scale = get_real(d, "nominal_scale", sc.nominal_scale, w);
  if (d.contains("nominal_arm") && !d["nominal_arm"].is_none()) {
    if (!py::isinstance<py::dict>(d["nominal_arm"])) throw py::type_error(w + ".nominal_arm must be a description");
    sc.nominal_arm = description_from_dict(d["nominal_arm"].cast<py::dict>());
  }
  sc.unknown = enum_of(d, "unknown", sc.unknown, w);
  const int P = sc.unknown == rac::Unknown::payload ? 10 : sc.unknown == rac::Unknown::all_links ? 10 * n : 10 + n - 1;
  sc.controller = typename Sc::Config(P, n);
  controller_from_dict(get_dict(d, "controller", w), sc.controller, n, P, Sc::Controller::M, w + ".controller");
  sc.path = path_from_dict(get_dict(d, "path", w), w + ".path");
  sc.q0 = rac::JointVec<N>::Zero(n);
  sc.qd0 = rac::JointVec<N>::Zero(n);
  sc.friction.viscous = rac::JointVec<N>::Zero(n);
  sc.friction.coulomb = rac::JointVec<N>::Zero(n);
  read_into(d, "q0", sc.q0, n, w);
  read_into(d, "qd0", sc.qd0, n, w);
  const py::dict f = get_dict(d, "friction", w);
  read_into(f, "viscous", sc.friction.viscous, n, w + ".friction");
  read_into(f, "coulomb", sc.friction.coulomb, n, w + ".friction");
  sc.friction.eps = get_real(f, "eps", sc.friction.eps, w + ".friction");
  const py::dict p = get_dict(d, "payload", w);
  sc.payload_enabled = get_bool(p, "enabled", sc.payload_enabled, w + ".payload");
  sc.payload_time = get_real(p, "time", sc.payload_time, w + ".payload");
  sc.payload_release_time = get_real(p, "release_time", sc.payload_release_time, w + ".payload");
  if (p.contains("parameters")) sc.payload = read_vec<10>(p["parameters"], w + ".payload.parameters");
  sc.duration = get_real(d, "duration", sc.duration, w);
  sc.substeps = get_int(d, "substeps", sc.substeps, w);
  sc.max_joint_speed = get_real(d, "max_joint_speed", sc.max_joint_speed, w);
  sc.orientation_logged = get_bool(d, "orientation_logged", sc.orientation_logged, w);
  sc.identify = get_bool(d, "identify", sc.identify, w);
  sc.identifier = identifier_from_dict(get_dict(d, "identifier", w), w + ".identifier");
  sensor_from_dict(get_dict(d, "sensor", w), sc.sensor, w + ".sensor");
  try {
    sc.validate();
    sc.controller.validate(P, n, w + ".controller.");
    if (sc.identify) sc.identifier.validate(w + ".identifier.");
    (void)sc.nominal_model();  // validates a nominal_arm (same chain) or the scale
  } catch (const std::invalid_argument& e) {
    throw py::value_error(e.what());
  }
  return sc;
}

}  // namespace racpy

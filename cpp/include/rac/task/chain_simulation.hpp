// rac/task/chain_simulation.hpp: the closed loop of a task scenario on a chain
// (the analogue of rac/simulation.hpp for N joints): the controller
// TaskController<ChainModel<N>, Task> sampled at its period with zero-order hold,
// the true arm integrated by RK4 between samples,
//   M(q) qdd + C(q, qd) qd + g(q) = tau - D qd - F_c tanh(qd / eps)      (ABA)
// with a payload (10 parameters in the tip frame) added to the last link at
// `payload_time` without telling the controller; every signal logged into buffers
// sized once for the run (the loop allocates nothing); divergence detected and
// reported. The controller reads the plant through the sensor of rac/sensor.hpp (joint
// noise, encoder resolution, velocity measured or differentiated, a tip-position
// sensor, dropout, delay) and its estimators (the velocity low-pass and the joint
// position filter, or in their place the model-based joint observer of
// rac/chain/joint_observer.hpp; the complementary tip filter on the controller's
// kinematics); the logged q, qd and errors are the true
// ones. The load identifier reads what the controller reads, and skips samples whose
// step the controller flagged as a fault (status::is_fault) and repeated (frozen) ones. Metrics of the claim
// (rac::task_metrics) at the end.
//
// RK4 and the friction's boundary layer. Inside |qd_i| < eps the smoothed Coulomb
// term is a stiff damper: linearised, qdd = -M^-1 D qd with D = diag(damping_i +
// F_v,i + F_c,i / eps), and RK4 is stable for h lambda_max(M^-1 D) < 2.785. The
// constructor evaluates h lambda at q0 (the true arm, empty) and, when it exceeds 2.5,
// raises `substeps` to ceil(dt lambda / 2) (scenario().substeps reports the number
// used). The rule reads the true arm: it is the simulator's, not the controller's.
#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Eigenvalues>

#include "rac/adaptation/load_identifier.hpp"
#include "rac/chain/chain.hpp"
#include "rac/chain/joint_observer.hpp"
#include "rac/chain/plant.hpp"
#include "rac/sensor.hpp"
#include "rac/task/chain_model.hpp"
#include "rac/task/controller.hpp"
#include "rac/task/so3.hpp"
#include "rac/task/task_path.hpp"

namespace rac {

/// The true arm's joint friction, added to what the URDF states (<dynamics>).
template <int N>
struct ChainFriction {
  JointVec<N> viscous = zero_or_empty<JointVec<N>>();  ///< [N m s/rad] (kDynamicJoints: empty = zero)
  JointVec<N> coulomb = zero_or_empty<JointVec<N>>();  ///< [N m] (kDynamicJoints: empty = zero)
  double eps = 0.02;                          ///< tanh velocity scale [rad/s] (smooth: RK4 keeps its order)
};

/// lambda_max(M(q)^-1 D) of the friction's linearised boundary layer (header of
/// ChainTaskSimulation): D = diag(URDF damping + viscous + coulomb / eps) [1/s].
template <int N>
inline double friction_stiffness(const SerialChain<N>& arm, const ChainFriction<N>& f, const JointVec<N>& q) {
  ChainData<N> d(arm);
  JointMat<N> M;
  crba(arm, d, q, M);
  const JointVec<N> D = arm.damping() + f.viscous + f.coulomb / f.eps;
  Eigen::GeneralizedSelfAdjointEigenSolver<JointMat<N>> es(JointMat<N>(D.asDiagonal()), M, Eigen::EigenvaluesOnly);
  return es.info() == Eigen::Success ? es.eigenvalues().maxCoeff() : 0.0;
}

/// The RK4 substeps per period of dt that keep h lambda <= 2 when `substeps` would
/// give h lambda > 2.5 (lambda = friction_stiffness); else `substeps`.
inline int stable_substeps(int substeps, double dt, double lambda) {
  const double h = dt / substeps;
  if (!(h * lambda > 2.5)) return substeps;
  return std::max(substeps, static_cast<int>(std::min(1000.0, std::ceil(dt * lambda / 2.0))));
}

/// Everything one closed-loop run of a chain task scenario needs. N = kDynamicJoints:
/// the joint count is the arm description's; q0, qd0 and the friction vectors may be
/// left empty (zero), the controller configuration must have the arm's size
/// (Config(num_parameters, dof), e.g. from nominal_gains and the other fields).
template <int N, template <class> class TaskT>
struct ChainTaskScenario {
  using Controller = TaskController<ChainModel<N>, TaskT>;
  using Config = typename Controller::Config;

  std::string name;
  ChainDescription arm;                 ///< the true arm (URDF)
  double nominal_scale = 0.8;           ///< nominal model = true masses and inertias x this (the stated error)
  /// A nominal model of its own (e.g. a CAD-derived URDF) instead of the true arm scaled:
  /// the same chain of joints; nominal_scale is then unused.
  std::optional<ChainDescription> nominal_arm;
  Unknown unknown = Unknown::payload;   ///< what the controller adapts
  Config controller = Config(10);
  TaskPath path;
  JointVec<N> q0 = zero_or_empty<JointVec<N>>(), qd0 = zero_or_empty<JointVec<N>>();  ///< initial state
  ChainFriction<N> friction;
  bool payload_enabled = false;
  double payload_time = 4.0;            ///< [s]
  double payload_release_time = std::numeric_limits<double>::infinity();  ///< the payload is let go [s] (inf: never)
  Params10 payload = Params10::Zero();  ///< tip frame, about the tip origin (spatial.hpp order)
  double duration = 10.0;               ///< [s]
  int substeps = 2;                     ///< RK4 steps per controller period (at least; header)
  double max_joint_speed = 20.0;        ///< |qd| beyond this counts as divergence [rad/s]
  bool orientation_logged = false;      ///< log log(R_d R^T) of the true tip (pose tasks)
  /// Run rac/adaptation/load_identifier.hpp beside the controller (it reads q, qd and the
  /// applied torque, never changes the torque) and log its payload estimate.
  bool identify = false;
  adaptation::LoadIdentifierConfig identifier;
  /// What the controller reads of the arm (rac/sensor.hpp): perfect by default. A tip
  /// sensor (x_noise_std > 0) hands the controller a measured tip position
  /// (Measurement::has_position). NaN velocity_cutoff / x_time_constant: derived at
  /// construction (ChainTaskSimulation::velocity_cutoff(), x_time_constant()).
  JointSensor sensor;

  /// The controller's (and the identifier's) model of the arm.
  SerialChain<N> nominal_model() const {
    return nominal_arm ? SerialChain<N>(*nominal_arm) : SerialChain<N>(arm).scaled(nominal_scale);
  }

  std::size_t steps() const noexcept { return static_cast<std::size_t>(std::llround(duration / controller.dt)); }

  /// The joint count: N, or the arm description's for kDynamicJoints.
  int dof() const noexcept {
    if constexpr (N == kDynamicJoints)
      return static_cast<int>(arm.joints.size());
    else
      return N;
  }

  /// A copy with the empty joint vectors of a kDynamicJoints scenario (q0, qd0, the
  /// friction) set to zero at the arm's count (fixed N: an unchanged copy).
  ChainTaskScenario sized() const {
    ChainTaskScenario s = *this;
    if constexpr (N == kDynamicJoints) {
      const int n = dof();
      for (JointVec<N>* v : {&s.q0, &s.qd0, &s.friction.viscous, &s.friction.coulomb})
        if (v->size() == 0 && n >= 1 && n <= kMaxJoints) v->setZero(n);
    }
    return s;
  }

  void validate() const {
    auto need = [&](bool ok, const std::string& field, const std::string& rule) {
      if (!ok) throw std::invalid_argument("ChainTaskScenario." + field + " " + rule);
    };
    need(std::isfinite(nominal_scale) && nominal_scale > 0.0, "nominal_scale", "must be finite and > 0");
    const int n = dof();
    if constexpr (N == kDynamicJoints) {
      need(n >= 1 && n <= kMaxJoints, "arm",
           "must have 1 to kMaxJoints = " + std::to_string(kMaxJoints) + " moving joints (got " + std::to_string(n) +
               ")");
      const std::string ns = std::to_string(n);
      need(q0.size() == n && qd0.size() == n, "q0", "and qd0 must have the arm's " + ns + " entries");
      need(friction.viscous.size() == n && friction.coulomb.size() == n, "friction",
           ".viscous and .coulomb must have the arm's " + ns + " entries");
    }
    path.validate("ChainTaskScenario.path");
    need(q0.allFinite() && qd0.allFinite(), "q0", "and qd0 must be finite");
    need(friction.viscous.allFinite() && (friction.viscous.array() >= 0.0).all(), "friction.viscous",
         "must be finite and >= 0");
    need(friction.coulomb.allFinite() && (friction.coulomb.array() >= 0.0).all(), "friction.coulomb",
         "must be finite and >= 0");
    need(std::isfinite(friction.eps) && friction.eps > 0.0, "friction.eps", "must be finite and > 0");
    need(std::isfinite(payload_time), "payload_time", "must be finite");
    need(!std::isnan(payload_release_time) && payload_release_time > payload_time, "payload_release_time",
         "must be after payload_time (inf: never)");
    if (payload_enabled) {
      try {
        chain_detail::check_inertia(payload, "ChainTaskScenario.payload");
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(std::string(e.what()) + " (a payload must be a physical rigid body)");
      }
    }
    need(std::isfinite(duration) && duration > 0.0 && duration <= 1e5, "duration", "must be finite, > 0, <= 1e5 s");
    need(substeps >= 1 && substeps <= 1000, "substeps", "must be in [1, 1000]");
    sensor.validate("ChainTaskScenario.sensor");
    need(std::isfinite(max_joint_speed) && max_joint_speed > 0.0, "max_joint_speed", "must be finite and > 0");
  }
};

/// The same scenario with the joint count chosen at run time (N = kDynamicJoints): every
/// field copied, the controller's configuration through its converting constructor. The
/// bindings run every arm through the kDynamicJoints loop; the shipped factories
/// (rac/task/scenarios.hpp) build fixed-N scenarios, converted here.
template <int N, template <class> class TaskT>
ChainTaskScenario<kDynamicJoints, TaskT> with_dynamic_joints(const ChainTaskScenario<N, TaskT>& s) {
  ChainTaskScenario<kDynamicJoints, TaskT> d;
  d.name = s.name;
  d.arm = s.arm;
  d.nominal_scale = s.nominal_scale;
  d.nominal_arm = s.nominal_arm;
  d.unknown = s.unknown;
  d.controller = typename ChainTaskScenario<kDynamicJoints, TaskT>::Config(s.controller);
  d.path = s.path;
  d.q0 = s.q0;
  d.qd0 = s.qd0;
  d.friction.viscous = s.friction.viscous;
  d.friction.coulomb = s.friction.coulomb;
  d.friction.eps = s.friction.eps;
  d.payload_enabled = s.payload_enabled;
  d.payload_time = s.payload_time;
  d.payload_release_time = s.payload_release_time;
  d.payload = s.payload;
  d.duration = s.duration;
  d.substeps = s.substeps;
  d.max_joint_speed = s.max_joint_speed;
  d.orientation_logged = s.orientation_logged;
  d.identify = s.identify;
  d.identifier = s.identifier;
  d.sensor = s.sensor;
  return d;
}

/// Logged signals of a chain run, row-major, one row per controller period.
struct ChainTaskLog {
  int dof = 0, num_parameters = 0;
  std::size_t n = 0;
  std::vector<double> t, q, qd, tau, p, p_d, e_p, e_o, P_hat;  ///< [s], N, N, N, 3, 3, 3, 3, P per row
  std::vector<double> payload_id;  ///< 10 per row: the load identifier's payload (empty if not run)
  std::vector<double> load_events; ///< times of its load events [s] (capacity reserved up front)
  std::vector<std::uint32_t> status;
  bool diverged = false;
  double divergence_time = std::numeric_limits<double>::quiet_NaN();
  std::uint32_t status_union = 0;
  /// The time at which the load identifier's payload mass had lain beyond its prior for
  /// 0.1 s in a row (NaN: never; adaptation::LoadIdentifier::beyond_prior).
  double prior_exceeded_time = std::numeric_limits<double>::quiet_NaN();
  /// Samples the load identifier did not use: faulted (the controller's status) or
  /// non-finite, and frozen (repeated bitwise); 0 without an identifier.
  std::uint64_t identifier_faulted = 0, identifier_stale = 0;
  double dt = 0.0;

  /// Size every signal for `rows` rows (payload_id too when `identified`; the rows' widths
  /// from `dof_` and `params`), zeroed. A log of gigabytes takes seconds to fault in, so
  /// each signal's storage is reserved in one allocation (untouched) and then zero-filled
  /// 2^16 rows at a time, reading *stop (if given) between two chunks: false when stopped
  /// (the sizes are then those reached). May throw std::bad_alloc.
  bool size_rows(std::size_t rows, int dof_, int params, bool identified, const std::atomic<bool>* stop = nullptr) {
    dof = dof_;
    num_parameters = params;
    const std::size_t N = static_cast<std::size_t>(dof_), P = static_cast<std::size_t>(params);
    const std::pair<std::vector<double>*, std::size_t> signals[] = {
        {&t, 1}, {&q, N}, {&qd, N}, {&tau, N}, {&p, 3}, {&p_d, 3}, {&e_p, 3}, {&e_o, 3}, {&P_hat, P},
        {&payload_id, identified ? std::size_t{10} : std::size_t{0}}};
    for (const auto& s : signals) s.first->reserve(s.second * rows);
    status.reserve(rows);
    constexpr std::size_t kChunkRows = std::size_t{1} << 16;
    for (std::size_t r = 0; r < rows;) {
      r = std::min(rows, r + kChunkRows);
      for (const auto& s : signals) s.first->resize(s.second * r);
      status.resize(r);
      if (r < rows && stop != nullptr && stop->load(std::memory_order_relaxed)) return false;
    }
    return true;
  }
};

/// The true arm of scenario `sc` as the plant its closed loop integrates (the one place
/// it is configured: ChainTaskSimulation and the Python binding scenario_plant call it):
/// one RK4 step per period at least, raised to keep h lambda_max(M^-1 D) <= 2 for the
/// friction's boundary layer (ChainTaskSimulation's header comment); the URDF's Coulomb
/// term as sign (coulomb_eps 0) with the scenario's own friction on top (tanh); the
/// payload from its time to its release. State: call reset(q0, qd0). Throws
/// std::invalid_argument on what the plant refuses.
template <int N, template <class> class TaskT>
ChainPlant<N> scenario_plant(const ChainTaskScenario<N, TaskT>& sc, const SerialChain<N>& truth) {
  ChainPlantConfig c;
  c.dt = sc.controller.dt;
  c.substeps = stable_substeps(sc.substeps, sc.controller.dt, friction_stiffness(truth, sc.friction, sc.q0));
  c.coulomb_eps = 0.0;
  c.friction = true;
  c.method = ForwardDynamicsMethod::aba;
  ChainPlant<N> plant(truth, c);
  plant.set_unmodelled_friction(sc.friction.viscous, sc.friction.coulomb, sc.friction.eps);
  if (sc.payload_enabled) plant.attach_payload(sc.payload, sc.payload_time, sc.payload_release_time);
  return plant;
}

/// Tag of ChainTaskSimulation's constructor that leaves the log to size_log().
struct DeferLog {};

/// The closed loop: construct (validates, allocates the log), then run().
template <int N, template <class> class TaskT>
class ChainTaskSimulation {
 public:
  using Scenario = ChainTaskScenario<N, TaskT>;
  using Controller = typename Scenario::Controller;

  explicit ChainTaskSimulation(const Scenario& sc) : ChainTaskSimulation(sc, DeferLog{}) { size_log(); }

  /// As above, but the log is not sized: call size_log() before run() (run() of an unsized
  /// log writes nothing). For a caller that sizes a large log where it can be interrupted.
  ChainTaskSimulation(const Scenario& sc, DeferLog)
      : sc_(sc.sized()),
        truth_((sc_.validate(), sc_.arm)),
        data_(truth_),
        ctrl_(ChainModel<N>(sc_.nominal_model(), sc_.unknown), sc_.controller),
        plant_(scenario_plant(sc_, truth_)) {
    const int N_ = truth_.dof();
    sc_.substeps = plant_.config().substeps;
    steps_ = sc_.steps();
    L_.dof = N_;
    L_.num_parameters = ctrl_.num_parameters();
    if (sc_.identify) {
      id_.emplace(sc_.nominal_model(), sc_.identifier);
      L_.load_events.reserve(adaptation::LoadIdentifier<N>::kMaxEvents);
    }
    // the sensor's estimators, their derived parameters resolved once (rac/sensor.hpp)
    JointSensor& s = sc_.sensor;
    observer_w_ = JointVec<N>::Zero(sc_.dof());
    if (uses_observer(s, dt_())) {
      s.estimator = JointEstimator::observer;
      const double k_q = sc_.controller.alpha * max_joint_gain();
      obs_.emplace(sc_.nominal_model(), dt_(), s.delay_samples);
      for (int i = 0; i < sc_.dof(); ++i) {
        const double k_v = sc_.controller.K_full ? sc_.controller.K_matrix(i, i) : sc_.controller.K[i];
        const double w = std::isnan(s.observer_intensity) ? derived_observer_intensity(s, dt_(), k_q, k_v, kTorqueStep)
                                                          : s.observer_intensity;
        observer_w_[i] = w;
        obs_->set_gain(i, observer_gain(position_noise_std(s), s.qd_noise_std, s.velocity == VelocitySource::measured,
                                        dt_(), w)
                              .L);
      }
      if (std::isnan(s.velocity_cutoff)) s.velocity_cutoff = 0.0;  // the observer in their place
      if (std::isnan(s.position_crossover)) s.position_crossover = 0.0;
    } else {
      s.estimator = JointEstimator::filter;
    }
    if (std::isnan(s.velocity_cutoff))
      s.velocity_cutoff = derived_velocity_cutoff(velocity_noise_std(s, dt_()), dt_(), loop_bandwidth(), kVelocityStep);
    if (std::isnan(s.position_crossover)) s.position_crossover = derived_position_crossover(s, dt_());
    if (std::isnan(s.x_time_constant)) s.x_time_constant = derived_x_time_constant(s.x_noise_std);
    vf_ = VelocityFilter<JointVec<N>>(s.velocity_cutoff, dt_());
    pf_ = PositionFilter<JointVec<N>>(s.position_crossover, dt_());
    x_beta_ = s.x_time_constant > 0.0 ? dt_() / (s.x_time_constant + dt_()) : 1.0;
    ring_.assign(static_cast<std::size_t>(s.delay_samples) + 1, Sample{});
    for (Sample& r : ring_) r.q = r.qd = JointVec<N>::Zero(N_);
    q_prev_ = JointVec<N>::Zero(N_);
  }

  /// Change per sample of the filtered joint velocity that derived_velocity_cutoff
  /// aims at [rad/s]: 1e-4 rad/s through K = kappa M (kappa 100 1/s, M about 1 kg m^2) is
  /// a torque change of about 0.01 N m per sample.
  static constexpr double kVelocityStep = 1e-4;

  /// Torque change per sample [N m, standard deviation] that the sensor noise may cause
  /// through the observer (derived_observer_intensity): a mean |dtau| of 0.016 N m per
  /// sample, a third of the claim's chattering bound of 0.05.
  static constexpr double kTorqueStep = 0.02;

  /// The controller's largest joint gain max_i K_ii [N m s/rad] (K_matrix or diag(K)).
  double max_joint_gain() const noexcept {
    double k = 0.0;
    for (int i = 0; i < sc_.dof(); ++i)
      k = std::max(k, sc_.controller.K_full ? sc_.controller.K_matrix(i, i) : sc_.controller.K[i]);
    return k;
  }

  /// The loop's bandwidth kappa [1/s]: max_i K_ii / M_k,ii(q0), the rate at which K
  /// (K_matrix or diag(K)) pulls each joint of the nominal model at q0 (kappa for
  /// K = kappa M_k, full or diagonal).
  double loop_bandwidth() const {
    const SerialChain<N> nom = sc_.nominal_model();
    ChainData<N> d(nom);
    JointMat<N> M;
    crba(nom, d, sc_.q0, M);
    double k = 0.0;
    for (int i = 0; i < nom.dof(); ++i) {
      const double Kii = sc_.controller.K_full ? sc_.controller.K_matrix(i, i) : sc_.controller.K[i];
      if (M(i, i) > 0.0) k = std::max(k, Kii / M(i, i));
    }
    return k;
  }

  /// Size the log for the run (the constructor does, unless given DeferLog), reading *stop
  /// between chunks of 2^16 rows (ChainTaskLog::size_rows): false when stopped. May throw
  /// std::bad_alloc.
  bool size_log(const std::atomic<bool>* stop = nullptr) {
    log_sized_ = L_.size_rows(steps_ + 1, truth_.dof(), ctrl_.num_parameters(), sc_.identify, stop);
    return log_sized_;
  }

  /// Run from the initial state; returns the log (rows 0..n-1 written); ends early once
  /// *stop is true (read every period). noexcept, no allocation. An unsized log (DeferLog,
  /// size_log() stopped) is returned with no row.
  const ChainTaskLog& run(const std::atomic<bool>* stop = nullptr) noexcept {
    if (!log_sized_) {
      L_.n = 0;
      return L_;
    }
    const double dt = sc_.controller.dt;
    ctrl_.reset();
    plant_.reset(sc_.q0, sc_.qd0, 0.0);  // validated at construction: does not throw here
    ChainTaskLog& L = L_;
    L.diverged = false;
    L.divergence_time = std::numeric_limits<double>::quiet_NaN();
    L.status_union = 0;
    L.prior_exceeded_time = std::numeric_limits<double>::quiet_NaN();
    L.identifier_faulted = L.identifier_stale = 0;
    prior_run_ = 0;
    L.dt = dt;
    const int P = L.num_parameters;
    const int n = truth_.dof();
    std::size_t row = 0;
    typename Controller::Measurement m;
    JointVec<N> tau_prev = JointVec<N>::Zero(n);
    if (id_) id_->reset();
    payload_events_ = -1;  // identifier_payload(): nothing cached
    L.load_events.clear();
    const JointSensor& S = sc_.sensor;
    noise_.seed(S.seed);
    vf_.reset();
    pf_.reset();
    if (obs_) obs_->reset();
    x_started_ = false;
    const std::size_t D = ring_.size();
    std::size_t slot_w = 0, slot_r = D > 1 ? 1 : 0;
    constexpr double nan = std::numeric_limits<double>::quiet_NaN();
    for (std::size_t k = 0;; ++k) {
      const double t = static_cast<double>(k) * dt;
      const JointVec<N>& q_ = plant_.q();
      const JointVec<N>& qd_ = plant_.qd();
      forward_kinematics(truth_, data_, q_);
      const Transform X = data_.oMtip;
      // the sensor (rac/sensor.hpp): sample k into slot k mod D, the controller reads
      // the one of delay_samples periods ago (the first sample before that)
      {
        Sample& s = ring_[slot_w];
        s.q = q_;
        if (S.encoder_resolution > 0.0)
          for (int i = 0; i < n; ++i) s.q[i] = S.encoder_resolution * std::round(q_[i] / S.encoder_resolution);
        if (S.q_noise_std > 0.0)
          for (int i = 0; i < n; ++i) s.q[i] += S.q_noise_std * noise_();
        if (S.velocity == VelocitySource::difference) {
          if (k == 0) s.qd.setZero(n);
          else s.qd = (s.q - q_prev_) / dt;
          q_prev_ = s.q;
        } else {
          s.qd = qd_;
          if (S.qd_noise_std > 0.0)
            for (int i = 0; i < n; ++i) s.qd[i] += S.qd_noise_std * noise_();
        }
        s.has_x = S.x_noise_std > 0.0;
        if (s.has_x)
          for (int i = 0; i < 3; ++i) s.x[i] = X.p[i] + S.x_noise_std * noise_();
        if (S.dropout_at(t)) {
          s.x.setConstant(nan);
          if (S.dropout_joints) {
            s.q.setConstant(nan);
            s.qd.setConstant(nan);
          }
        }
        if (k == 0)
          for (Sample& r : ring_) r = s;
      }
      const Sample& sm = ring_[slot_r];
      slot_w = slot_w + 1 == D ? 0 : slot_w + 1;
      slot_r = slot_r + 1 == D ? 0 : slot_r + 1;
      m.q = sm.q;
      m.qd = sm.qd;
      vf_.apply(m.qd);
      pf_.apply(m.q, m.qd);
      if (obs_) obs_->update(m.q, m.qd);
      m.has_position = sm.has_x;
      if (sm.has_x) m.position = fuse_tip(sm);
      const TaskReference ref = sc_.path(t);
      for (int i = 0; i < P; ++i) L.P_hat[P * row + i] = ctrl_.P_hat()[i];  // the estimate used at t
      const auto& out = ctrl_.step(m, ref);
      if (obs_) obs_->applied(out.tau);
      L.status_union |= out.status;
      L.t[row] = t;
      for (int i = 0; i < n; ++i) {
        L.q[n * row + i] = q_[i];
        L.qd[n * row + i] = qd_[i];
        L.tau[n * row + i] = out.tau[i];
      }
      const Eigen::Vector3d e = ref.p - X.p;
      const Eigen::Vector3d eo =
          sc_.orientation_logged ? Eigen::Vector3d(so3::log(ref.R * X.R.transpose())) : Eigen::Vector3d::Zero();
      for (int i = 0; i < 3; ++i) {
        L.p[3 * row + i] = X.p[i];
        L.p_d[3 * row + i] = ref.p[i];
        L.e_p[3 * row + i] = e[i];
        L.e_o[3 * row + i] = eo[i];
      }
      L.status[row] = out.status;
      if (id_) {
        // the identifier sees what a real one would: (q_k, qd_k), the torque held since t_{k-1}
        // and the controller's status (a faulted sample is no evidence of a load)
        // (an event is reported at its detection time, once confirmed: LoadIdentifierConfig::confirm_time)
        if (id_->update(m.q, m.qd, tau_prev, out.status) && L.load_events.size() < L.load_events.capacity())
          L.load_events.push_back(id_->last_event_time());
        L.identifier_faulted = id_->faulted_samples();
        L.identifier_stale = id_->stale_samples();
        // beyond the prior for 0.1 s in a row (the estimate's start-up transient is not)
        prior_run_ = id_->beyond_prior() ? prior_run_ + 1 : 0;
        if (std::isnan(L.prior_exceeded_time) && static_cast<double>(prior_run_) * dt >= 0.1 - 1e-12)
          L.prior_exceeded_time = t;
        const Params10& pl = identifier_payload();
        for (int i = 0; i < 10; ++i) L.payload_id[10 * row + i] = pl[i];
        tau_prev = out.tau;
      }
      ++row;
      if (k >= steps_ || (stop && stop->load(std::memory_order_relaxed))) break;
      // the true arm over the coming period (a non-finite result leaves its state as it
      // was and says so: the run has diverged)
      if (plant_.step(out.tau) & (status::kFaultNumerical | status::kFaultNonFinite)) {
        L.diverged = true;
      } else if (plant_.qd().cwiseAbs().maxCoeff() > sc_.max_joint_speed) {
        L.diverged = true;
      }
      if (L.diverged) {
        L.divergence_time = static_cast<double>(k + 1) * dt;
        break;
      }
    }
    L.n = row;
    return L;
  }

  const ChainTaskLog& log() const noexcept { return L_; }
  const Scenario& scenario() const noexcept { return sc_; }
  const SerialChain<N>& truth() const noexcept { return truth_; }
  Controller& controller() noexcept { return ctrl_; }
  /// The load identifier (null unless the scenario sets identify).
  const adaptation::LoadIdentifier<N>* identifier() const noexcept { return id_ ? &*id_ : nullptr; }

  /// The estimators' parameters in use (derived where the scenario left NaN).
  double velocity_cutoff() const noexcept { return sc_.sensor.velocity_cutoff; }
  double position_crossover() const noexcept { return sc_.sensor.position_crossover; }
  double x_time_constant() const noexcept { return sc_.sensor.x_time_constant; }
  /// The observer's process intensity per joint [rad^2/s^5] (derived or the scenario's;
  /// zeros without an observer).
  const JointVec<N>& observer_intensities() const noexcept { return observer_w_; }

 private:
  /// One sensor sample (header comment of rac/sensor.hpp).
  struct Sample {
    JointVec<N> q, qd;
    Eigen::Vector3d x = Eigen::Vector3d::Zero();
    bool has_x = false;
  };
  double dt_() const noexcept { return sc_.controller.dt; }
  /// The complementary tip filter: FK(q_m) on the controller's kinematics plus the
  /// low-passed residual x_m - FK(q_m); x_m as it is without a time constant or when the
  /// sample is not finite (the controller flags it).
  Eigen::Vector3d fuse_tip(const Sample& sm) noexcept {
    if (!(x_beta_ < 1.0) || !sm.x.allFinite() || !sm.q.allFinite()) return sm.x;
    forward_kinematics(ctrl_.model().chain(), nominal_data_, sm.q);
    const Eigen::Vector3d fk = nominal_data_.oMtip.p;
    const Eigen::Vector3d r = sm.x - fk;
    if (!x_started_) {
      x_res_ = r;
      x_started_ = true;
    } else {
      x_res_ += x_beta_ * (r - x_res_);
    }
    return fk + x_res_;
  }
  /// id_->payload() (a projection onto the prior's consistent set), computed again only
  /// when what it reads changed: the raw payload block of the estimate (bit for bit) and
  /// whether the block is open (!start_unloaded or an event seen, i.e. the event count).
  /// With the identifier's decimation the estimate moves every decimation-th period.
  const Params10& identifier_payload() noexcept {
    const int k0 = id_->payload_index();
    const double* x = id_->estimate().data() + k0;
    if (id_->events() != payload_events_ || id_->payload_open() != payload_open_ ||
        std::memcmp(x, payload_raw_.data(), 10 * sizeof(double)) != 0) {
      payload_ = id_->payload();
      std::memcpy(payload_raw_.data(), x, 10 * sizeof(double));
      payload_events_ = id_->events();
      payload_open_ = id_->payload_open();
    }
    return payload_;
  }
  Scenario sc_;
  SerialChain<N> truth_;
  ChainData<N> data_;
  Controller ctrl_;
  std::optional<adaptation::LoadIdentifier<N>> id_;
  ChainPlant<N> plant_;  ///< the true arm (rac/chain/plant.hpp: the one chain plant)
  Gaussian noise_;                    ///< the sensor's noise (rac/sensor.hpp)
  std::vector<Sample> ring_;          ///< the delay line, delay_samples + 1 slots
  JointVec<N> q_prev_;                ///< the previous q sample (velocity = difference)
  VelocityFilter<JointVec<N>> vf_;
  PositionFilter<JointVec<N>> pf_;
  std::optional<JointObserver<N>> obs_;  ///< in place of vf_, pf_ (estimator = observer)
  JointVec<N> observer_w_;               ///< its process intensity per joint (zeros: no observer)
  ChainData<N> nominal_data_{ctrl_.model().chain()};  ///< the complementary filter's FK
  double x_beta_ = 1.0;
  Eigen::Vector3d x_res_ = Eigen::Vector3d::Zero();
  bool x_started_ = false;
  bool payload_open_ = false;  ///< identifier_payload()'s cache key, with payload_events_
  Params10 payload_ = Params10::Zero(), payload_raw_ = Params10::Zero();  ///< identifier_payload()'s cache
  int payload_events_ = -1;                                              ///< its event count (-1: empty)
  std::size_t steps_ = 0;
  bool log_sized_ = false;
  long prior_run_ = 0;  ///< samples in a row with the identifier beyond its prior
  ChainTaskLog L_;
};

/// The outcome figures of the claim, from a log.
struct TaskMetrics {
  double max_e_mm = NAN;           ///< max |e_p| over [t_from, end] outside [t_event, t_event + recovery_window] [mm]
  double max_e_deg = NAN;          ///< the same for |e_o| [deg]
  double max_e_after_event_mm = NAN;  ///< max |e_p| in [t_event, t_event + recovery_window] [mm]
  double recovery_s = NAN;         ///< time from the event until |e_p| stays below the bound [s] (NaN: never)
  double torque_ratio = NAN;       ///< max |tau_i| / effort_i
  double chattering = NAN;         ///< max over joints of mean |tau_i[k+1] - tau_i[k]| [N m/sample]
  double rms_e_mm = NAN;           ///< RMS |e_p| over [t_from, end] [mm]
};

/// Figures of `L` (t_event < 0: no event). `effort` the per-joint limits.
template <class Vec>
inline TaskMetrics task_metrics(const ChainTaskLog& L, const Vec& effort, double t_from = 1.0, double t_event = -1.0,
                                double recovery_window = 0.5, double bound_mm = 1.0) {
  TaskMetrics r;
  const int N = L.dof;
  if (L.n < 2) return r;
  double me = 0.0, mo = 0.0, mev = 0.0, tr = 0.0, ss = 0.0;
  std::size_t cnt = 0;
  double last_above = -1.0;
  for (std::size_t k = 0; k < L.n; ++k) {
    const double t = L.t[k];
    const double e = 1e3 * std::sqrt(L.e_p[3 * k] * L.e_p[3 * k] + L.e_p[3 * k + 1] * L.e_p[3 * k + 1] +
                                     L.e_p[3 * k + 2] * L.e_p[3 * k + 2]);
    const double eo = (180.0 / M_PI) * std::sqrt(L.e_o[3 * k] * L.e_o[3 * k] + L.e_o[3 * k + 1] * L.e_o[3 * k + 1] +
                                                 L.e_o[3 * k + 2] * L.e_o[3 * k + 2]);
    for (int i = 0; i < N; ++i) tr = std::max(tr, std::abs(L.tau[N * k + i]) / effort[i]);
    const bool in_event = t_event >= 0.0 && t >= t_event && t < t_event + recovery_window;
    if (t_event >= 0.0 && t >= t_event) {
      if (in_event) mev = std::max(mev, e);
      if (e >= bound_mm) last_above = t;
    }
    if (t >= t_from) {
      ss += e * e;
      ++cnt;
      if (!in_event) {
        me = std::max(me, e);
        mo = std::max(mo, eo);
      }
    }
  }
  double ch = 0.0;
  for (int i = 0; i < N; ++i) {
    double s = 0.0;
    for (std::size_t k = 1; k < L.n; ++k) s += std::abs(L.tau[N * k + i] - L.tau[N * (k - 1) + i]);
    ch = std::max(ch, s / static_cast<double>(L.n - 1));
  }
  r.max_e_mm = me;
  r.max_e_deg = mo;
  r.max_e_after_event_mm = t_event >= 0.0 ? mev : NAN;
  r.recovery_s = t_event < 0.0 ? NAN : (last_above < 0.0 ? 0.0 : (last_above + L.dt - t_event));
  if (t_event >= 0.0 && last_above >= L.t[L.n - 1]) r.recovery_s = NAN;
  r.torque_ratio = tr;
  r.chattering = ch;
  r.rms_e_mm = cnt ? std::sqrt(ss / static_cast<double>(cnt)) : NAN;
  return r;
}

}  // namespace rac

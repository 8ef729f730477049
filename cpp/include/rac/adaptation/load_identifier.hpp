// rac/adaptation/load_identifier.hpp: weighing a payload that nobody announced.
//
// Why a separate estimator. A payload rigidly attached at the tip changes only the
// last link's 10 parameters, so from motion data alone a payload and an error in the
// last link's nominal model are the same thing (rac/task/chain_model.hpp). With the
// stated 20 % error on the Panda's last link (1.2 kg with the hand) no estimator can
// tell a 2 kg payload from 2.3 kg; what tells them apart is time: the arm does not
// change, the load does. LoadIdentifier therefore learns the arm while it is empty,
// watches its own prediction error for a load change, and weighs the change.
//
// The model (linear in the unknowns x, from the nominal chain theta_k):
//   tau = Y_sl(q, qd, qd, qdd) theta_k                     (nominal, rac/chain/regressor.hpp)
//       + sum_i d_i Y_i theta_k,i                          (link i scaled by 1 + d_i: the
//                                                           stated "masses and inertias" error)
//       + F_v qd + F_c sign(qd)                            (joint friction, per joint)
//       + Y_N T pi_p                                       (payload pi_p, tip frame; T of
//                                                           SerialChain::payload_in_last_frame)
//   x = [d_1 .. d_N, F_v,1 .. F_v,N, F_c,1 .. F_c,N, pi_p]  (P = 3N + 10)
// sampled per period k with the torque tau_{k-1} held over [t_{k-1}, t_k] (zero-order
// hold), the state at the midpoint and the mean acceleration of that period:
//   q_m = (q_{k-1} + q_k) / 2,  v_m = (qd_{k-1} + qd_k) / 2,  a_m = (qd_k - qd_{k-1}) / dt
//   y_k = tau_{k-1} - Y_sl(q_m, v_m, v_m, a_m) theta_k = Phi_k x + noise
// Recursive least squares with the prior as the initial covariance (a Kalman filter on a
// constant x):
//   r = y - Phi x,  S = sigma^2 I + Phi Pc Phi^T,  K = Pc Phi^T S^-1,
//   x += K r,  Pc -= K Phi Pc,   chi2 = r^T S^-1 r.
// The payload block starts closed (its covariance 0: the arm starts empty, stated by
// `start_unloaded`), so the first seconds identify the arm alone. Load change: once the
// identifier has settled (after `arm_time` and `detect_samples` quiet samples), a
// sample whose a-priori residual power |r|^2 / N exceeds `detect_factor` times its
// running mean (floor sigma^2) is withheld from the update; `detect_samples` of them in
// a row are a load event: the payload block's covariance is opened to its prior and the
// withheld data are explained from then on by the payload (the arm's covariance, small
// by then, keeps the arm where it is). A later event (the load released or changed)
// reopens it again. The reported payload is the estimate projected onto the physically
// consistent set with the payload prior (pseudo-inertia >= 0, mass interval, CoM box;
// rac/adaptation/consistent.hpp): projection onto the consistent set.
//
// What is not evidence (a glitch must not weigh a load). A sample is used only if it is
// finite, the controller did not flag its step as a fault (the `status` passed to
// update(): range, non-finite, numerical), and it is new: a (q, qd) bitwise equal to the
// previous sample's is a frozen or repeated reading (a stalled bus, a held sample, a
// zeroed register read twice), and no sensor with noise or a moving arm repeats itself to
// the last bit. Each of them is a gap: no difference is formed across it (the mean
// acceleration of a period needs two fresh samples in a row); so is a sample whose
// residual lies beyond a million standard deviations (chi2 > 1e12: a torque of 1e300
// would otherwise move x to 1e298). The running mean of the
// residual power learns from quiet samples only (power <= detect_factor x level), so the
// large residuals while a load is being explained, or those of a glitch that got through,
// do not raise the detection threshold and hide the next, real change. And a load event
// must weigh something: a detection opens the payload block at once, but it is reported
// (update() returns true, events() counts it, at the detection's time) only if after
// `confirm_time` the raw payload mass has moved by more than `confirm_mass` from its
// value before the detection; otherwise the detection was the arm itself (a glitch's
// aftermath, a motion the link scales were not yet fitted for) and is dropped
// (rejected_events()); a payload block that was closed before it is closed again.
//
// Computed without the N x 10N regressor: at v = qd, Y_sl theta_k, the columns Y_i theta_k,i
// and Y_N T are one pass of rac/chain/link_torques.hpp (Y_N T = the last block in the tip
// frame). The covariance step in square-root form, on the symmetric Pc: with G = Pc Phi^T
// and S = L L^T, W = L^-1 G^T and z = L^-1 r give K r = W^T z, K Phi Pc = W^T W and
// chi2 = |z|^2 (rls_update); while the payload block is closed its rows and columns of
// Pc are zero and the step runs on the first 3N entries only (the same numbers).
// Not a control law: it reads (q, qd, tau) and never changes the torque. noexcept,
// allocation-free (fixed-size matrices, P <= 31 for N = 7; N = kDynamicJoints: bounded
// storage for kMaxJoints, P <= 46); cost about one RNEA pass and
// a rank-N update of a P x P covariance per period (`decimation` thins it).
#pragma once

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

#include "rac/adaptation/bounds.hpp"
#include "rac/adaptation/consistent.hpp"
#include "rac/chain/chain.hpp"
#include "rac/chain/link_torques.hpp"
#include "rac/types.hpp"

namespace rac {
namespace adaptation {

/// Configuration of LoadIdentifier; every prior is a stated uncertainty, never the truth.
struct LoadIdentifierConfig {
  double dt = 1e-3;              ///< sampling period [s]
  int decimation = 1;            ///< use every k-th period
  double scale_sigma = 0.5;      ///< prior std of each link's scale error d_i (stated 20 %, x 2.5)
  double viscous_sigma = 1.0;    ///< prior std of F_v [N m s/rad]
  double coulomb_sigma = 1.0;    ///< prior std of F_c [N m]
  double payload_mass_sigma = 3.0;       ///< prior std of the payload mass [kg]
  double payload_com_sigma = 0.15;       ///< prior std of its centre of mass [m] (first moment: m_sigma x this)
  double payload_inertia_sigma = 0.05;   ///< prior std of its inertia entries [kg m^2]
  double torque_sigma = 0.1;     ///< std of the torque model's residual [N m]
  bool start_unloaded = true;    ///< payload block closed until the first load event
  double arm_time = 1.0;         ///< no load event is declared before this [s]
  /// Residual power above this x its running mean: a suspect sample. 30: a Gaussian
  /// residual's power ratio |r|^2 / (N sigma^2) exceeds 30 with probability below 1e-30
  /// per sample at N >= 6 joints (and detect_samples of them in a row are asked for); the
  /// margin is for the model error's non-Gaussian peaks. On the shipped paths no false
  /// event; the Panda's smallest payload weighed is 0.3 kg (0.297 kg; at 100, the earlier default
  /// 0.6 kg was the smallest), docs/sensors.md.
  double detect_factor = 30.0;
  int detect_samples = 10;       ///< suspect samples in a row that make a load event
  double noise_time = 0.5;       ///< time constant of the running mean of the residual power [s]
  /// A detection is a load event only if the raw payload mass moved by more than
  /// confirm_mass [kg] within confirm_time [s] (0: every detection is an event at once).
  double confirm_time = 0.3;
  double confirm_mass = 0.05;
  RigidBodyPrior payload_prior;  ///< mass interval and CoM box of the reported payload (tip frame)

  void validate(const std::string& w = "LoadIdentifierConfig.") const {
    auto need = [&](bool ok, const char* name, const char* rule) {
      if (!ok) throw std::invalid_argument(w + name + " " + rule);
    };
    need(std::isfinite(dt) && dt > 0.0 && dt <= 1.0, "dt", "must be finite, > 0 and <= 1 s");
    need(decimation >= 1 && decimation <= 1000, "decimation", "must be in [1, 1000]");
    for (double s : {scale_sigma, viscous_sigma, coulomb_sigma, payload_mass_sigma, payload_com_sigma,
                     payload_inertia_sigma})
      need(std::isfinite(s) && s >= 0.0, "scale_sigma", "and the other prior deviations must be finite and >= 0");
    need(std::isfinite(torque_sigma) && torque_sigma > 0.0, "torque_sigma", "must be finite and > 0");
    need(std::isfinite(arm_time) && arm_time >= 0.0, "arm_time", "must be finite and >= 0");
    need(std::isfinite(detect_factor) && detect_factor > 1.0, "detect_factor", "must be finite and > 1");
    need(detect_samples >= 1 && detect_samples <= 10000, "detect_samples", "must be in [1, 10000]");
    need(std::isfinite(noise_time) && noise_time > 0.0, "noise_time", "must be finite and > 0");
    need(std::isfinite(confirm_time) && confirm_time >= 0.0 && confirm_time <= 60.0, "confirm_time",
         "must be finite and in [0, 60] s");
    need(std::isfinite(confirm_mass) && confirm_mass >= 0.0, "confirm_mass", "must be finite and >= 0");
    payload_prior.validate(w + "payload_prior.");
  }
};

template <int N>
class LoadIdentifier {
 public:
  /// Unknowns 3N + 10 and the first index of the payload block in x, 3N (N = kDynamicJoints:
  /// Eigen::Dynamic; see num_unknowns() and payload_index()).
  static constexpr int P = N == kDynamicJoints ? Eigen::Dynamic : 3 * N + 10;
  static constexpr int kPayload = N == kDynamicJoints ? Eigen::Dynamic : 3 * N;
  static constexpr int kMaxP = 3 * max_joints_v<N> + 10;  ///< storage bound of the unknowns
  using VecN = JointVec<N>;
  using VecP = BoundedMatrix<P, 1, kMaxP, 1>;
  using MatP = BoundedMatrix<P, P, kMaxP, kMaxP>;
  using Phi = BoundedMatrix<N, P, max_joints_v<N>, kMaxP>;
  static constexpr int kMaxEvents = 16;

  LoadIdentifier(const SerialChain<N>& nominal, const LoadIdentifierConfig& cfg)
      : model_(nominal), data_(model_), cfg_(cfg) {
    cfg_.validate();
    const int n = dof(), p = num_unknowns();
    theta_k_ = model_.parameters();
    P0_.setZero(p);
    x_.setZero(p);
    Pc_.setZero(p, p);
    C_.setZero(n, n);
    Yp_.setZero(n, 10);
    phi_.setZero(n, p);
    G_.setZero(p, n);
    S_.setZero(n, n);
    q_prev_.setZero(n);
    qd_prev_.setZero(n);
    for (int i = 0; i < n; ++i) {
      P0_(i) = cfg_.scale_sigma * cfg_.scale_sigma;
      P0_(n + i) = cfg_.viscous_sigma * cfg_.viscous_sigma;
      P0_(2 * n + i) = cfg_.coulomb_sigma * cfg_.coulomb_sigma;
    }
    const double sm = cfg_.payload_mass_sigma, sh = cfg_.payload_mass_sigma * cfg_.payload_com_sigma,
                 sI = cfg_.payload_inertia_sigma;
    P0_.template segment<10>(payload_index()) << sm * sm, sh * sh, sh * sh, sh * sh, sI * sI, sI * sI, sI * sI, sI * sI,
        sI * sI, sI * sI;
    reset();
  }

  void reset() noexcept {
    x_.setZero();
    Pc_ = P0_.asDiagonal();
    if (cfg_.start_unloaded) close_payload();
    have_prev_ = false;
    k_ = 0;
    suspect_ = 0;
    quiet_ = 0;
    noise_ = cfg_.torque_sigma * cfg_.torque_sigma;
    events_ = 0;
    last_chi2_ = 0.0;
    payload_open_ = !cfg_.start_unloaded;
    seen_ = false;
    faulted_ = 0;
    stale_ = 0;
    pending_ = false;
    rejected_ = 0;
    last_event_time_ = NAN;
  }

  /// One period: the measured (q_k, qd_k), the torque applied over the period that ended
  /// at t_k and the controller's status word of this step (rac/types.hpp). Returns true
  /// when this sample declared a load event. A faulted, non-finite or repeated sample is
  /// a gap (header comment), counted by faulted_samples() / stale_samples().
  bool update(const VecN& q, const VecN& qd, const VecN& tau_applied,
              std::uint32_t controller_status = status::kOk) noexcept {
    bool event = false;
    const int n = dof();
    if constexpr (N == kDynamicJoints) {
      if (q.size() != n || qd.size() != n || tau_applied.size() != n) {  // not this arm's: a gap
        have_prev_ = false;
        ++k_;
        return false;
      }
    }
    if (status::is_fault(controller_status) || !(q.allFinite() && qd.allFinite() && tau_applied.allFinite())) {
      have_prev_ = false;  // a gap: the next sample starts a new difference
      ++faulted_;
      ++k_;
      return false;
    }
    if (seen_ && (q.array() == q_prev_.array()).all() && (qd.array() == qd_prev_.array()).all()) {
      have_prev_ = false;  // frozen or repeated: no new information, a gap
      ++stale_;
      ++k_;
      return false;
    }
    if (have_prev_ && (k_ % static_cast<std::uint64_t>(cfg_.decimation)) == 0) {
      const VecN qm = 0.5 * (q_prev_ + q), vm = 0.5 * (qd_prev_ + qd);
      const VecN am = (qd - qd_prev_) / cfg_.dt;
      // Y_sl(q_m, v_m, v_m, a_m) theta_k, its per-link columns and the payload's columns in one pass
      const VecN y = tau_applied - link_torques(model_, data_, theta_k_, qm, vm, am, model_.tip(), C_, Yp_);
      phi_.template leftCols<N>(n) = C_;
      for (int i = 0; i < n; ++i) {
        phi_(i, n + i) = vm[i];
        phi_(i, 2 * n + i) = vm[i] > 0.0 ? 1.0 : (vm[i] < 0.0 ? -1.0 : 0.0);
      }
      phi_.template rightCols<10>() = Yp_;
      const VecN r = y - phi_ * x_;
      const double power = r.squaredNorm() / n;
      const double t = static_cast<double>(k_) * cfg_.dt;
      bool use = true, detected = false;
      const double level = std::max(noise_, cfg_.torque_sigma * cfg_.torque_sigma);
      const bool armed = t >= cfg_.arm_time && quiet_ >= cfg_.detect_samples;
      if (armed && power > cfg_.detect_factor * level) {
        ++suspect_;
        use = false;
        if (suspect_ >= cfg_.detect_samples) {  // a detection: the payload block opens now
          if (!pending_) {
            pre_open_ = payload_open_;
            pre_mass_ = payload_open_ ? x_[payload_index()] : 0.0;
          }
          open_payload();
          detected = true;
          pending_ = true;
          pending_time_ = t;
          suspect_ = 0;
          quiet_ = 0;
          use = true;
          if (cfg_.confirm_time <= 0.0) event = confirm(true);
        }
      } else {
        suspect_ = 0;
      }
      if (use) {
        // closed payload block: its rows and columns of Pc are 0, it adds nothing (exactly)
        if (payload_open_)
          rls_update<P>(r, num_unknowns());
        else
          rls_update<kPayload>(r, payload_index());
        if (!detected && power <= cfg_.detect_factor * level) {
          // the level learns from quiet samples only
          const double a = std::min(1.0, cfg_.dt * cfg_.decimation / cfg_.noise_time);
          noise_ += a * (power - noise_);
          ++quiet_;
        }
      }
      if (pending_ && t >= pending_time_ + cfg_.confirm_time - 1e-12)
        event = confirm(std::fabs(x_[payload_index()] - pre_mass_) > cfg_.confirm_mass);
    }
    q_prev_ = q;
    qd_prev_ = qd;
    have_prev_ = true;
    seen_ = true;
    ++k_;
    return event;
  }

  /// The payload's 10 parameters (tip frame, about its origin), projected onto the
  /// consistent set of the prior; zero while no load event has been seen (start_unloaded).
  Params10 payload() const noexcept {
    if (!payload_open_) return Params10::Zero();
    Params10 p = x_.template segment<10>(payload_index());
    project_consistent(p, cfg_.payload_prior);
    return p;
  }
  /// True once a load is open and its raw (unprojected) mass lies beyond the prior's
  /// mass interval by more than max(0.05 kg, 2 % of its upper bound, three standard
  /// deviations of the estimate): a payload heavier (or lighter) than the prior allows,
  /// e.g. above the arm's rated payload, and not the estimate's start-up transient.
  bool beyond_prior() const noexcept {
    if (!payload_open_) return false;
    const int i = payload_index();
    const double m = x_[i], hi = cfg_.payload_prior.mass_hi, lo = cfg_.payload_prior.mass_lo;
    const double margin = std::fmax(std::fmax(0.05, 0.02 * std::fabs(hi)), 3.0 * std::sqrt(std::fmax(0.0, Pc_(i, i))));
    return m > hi + margin || m < lo - margin;
  }
  /// The raw estimate x (header order): link scale errors, friction, payload (unprojected).
  const VecP& estimate() const noexcept { return x_; }
  const MatP& covariance() const noexcept { return Pc_; }
  int events() const noexcept { return events_; }
  /// Whether the payload block is open (a load seen, or start_unloaded false).
  bool payload_open() const noexcept { return payload_open_; }
  /// The detection time of the latest load event [s] (NaN before the first); update()
  /// returns true confirm_time after it.
  double last_event_time() const noexcept { return last_event_time_; }
  /// The time of the latest sample given to update() [s], counted from the first (0 before any).
  double time() const noexcept { return k_ > 0 ? static_cast<double>(k_ - 1) * cfg_.dt : 0.0; }
  /// Detections dropped because the payload they opened weighed nothing new (confirm_mass).
  int rejected_events() const noexcept { return rejected_; }
  /// Samples not used because the controller flagged a fault, a value was not finite, or
  /// the residual was implausible (chi2 above 1e12: a million standard deviations).
  std::uint64_t faulted_samples() const noexcept { return faulted_; }
  /// Samples not used because (q, qd) repeated the previous sample bitwise (frozen).
  std::uint64_t stale_samples() const noexcept { return stale_; }
  /// Time of event i (i < min(events(), kMaxEvents)) [s], from the first update.
  double event_time(int i) const noexcept { return (i >= 0 && i < events_ && i < kMaxEvents) ? event_time_[i] : NAN; }
  double chi2() const noexcept { return last_chi2_; }
  double residual_power() const noexcept { return noise_; }
  const LoadIdentifierConfig& config() const noexcept { return cfg_; }
  /// The joint count (N, or the model's for kDynamicJoints).
  int dof() const noexcept { return model_.dof(); }
  /// The number of unknowns, 3N + 10.
  int num_unknowns() const noexcept { return 3 * dof() + 10; }
  /// The first index of the payload block in x, 3N.
  int payload_index() const noexcept { return 3 * dof(); }

 private:
  static constexpr int kRows = 16;  ///< rows of G accumulated at once (in registers)
  /// g[0..R) = sum_t cf[t] Pc(0..R, idx[t]) (Pc column-major, leading dimension ld).
  template <int R>
  static void combine(const double* Pc, int ld, const int* idx, const double* cf, int nt, double* g) noexcept {
    double acc[R];
    for (int u = 0; u < R; ++u) acc[u] = 0.0;
    for (int t = 0; t < nt; ++t) {
      const double c = cf[t];
      const double* col = Pc + idx[t] * ld;
      for (int u = 0; u < R; ++u) acc[u] += c * col[u];
    }
    for (int u = 0; u < R; ++u) g[u] = acc[u];
  }
  /// The same for a run-time R < kRows (the same sums in the same order).
  static void combine_rows(int R, const double* Pc, int ld, const int* idx, const double* cf, int nt,
                           double* g) noexcept {
    double acc[kRows];
    for (int u = 0; u < R; ++u) acc[u] = 0.0;
    for (int t = 0; t < nt; ++t) {
      const double c = cf[t];
      const double* col = Pc + idx[t] * ld;
      for (int u = 0; u < R; ++u) acc[u] += c * col[u];
    }
    for (int u = 0; u < R; ++u) g[u] = acc[u];
  }

  /// The RLS step on the leading M entries of x (M = P, or 3N while the payload block is
  /// closed and its rows and columns of Pc are zero): with G = Pc Phi^T (P x N, from the
  /// sparsity of Phi: its first N columns are upper triangular, the friction ones
  /// diagonal), S = Phi G + sigma^2 I = L L^T, W^T = G L^-T and z = L^-1 r,
  ///   K r = W^T z,  K Phi Pc = W^T W,  chi2 = |z|^2,
  /// so x += W^T z and the lower triangle of Pc -= W^T W in place (then mirrored).
  /// Rejected (x, Pc unchanged) unless S is positive definite, the new x is finite and
  /// b = max diag Pc + |W|_F^2 < 1e300: b finite means W finite, and every entry of
  /// Pc - W^T W is then finite (|W^T W|_ab <= |W|_F^2, |Pc_ab| <= max diag Pc).
  template <int MC>
  void rls_update(const VecN& r, int m) noexcept {
    const int M = MC == Eigen::Dynamic ? m : MC;  // a constant for a fixed N
    const int n = dof(), np = num_unknowns(), kp = payload_index();
    const int ld = static_cast<int>(Pc_.rows());  // leading dimension of Pc_ and G_ (P)
    auto Pc = Pc_.template topLeftCorner<MC, MC>(M, M);
    auto G = G_.template topRows<MC>(M);
    for (int j = 0; j < n; ++j) {  // G(:, j) = sum over the nonzeros of row j of Phi
      int idx[kMaxP];
      double cf[kMaxP];
      int nt = 0;
      for (int i = j; i < n; ++i, ++nt) idx[nt] = i;
      idx[nt++] = n + j;
      idx[nt++] = 2 * n + j;
      if (M == np)
        for (int i = kp; i < np; ++i, ++nt) idx[nt] = i;
      for (int t = 0; t < nt; ++t) cf[t] = phi_(j, idx[t]);
      int a = 0;
      for (; a + kRows <= M; a += kRows) combine<kRows>(Pc_.data() + a, ld, idx, cf, nt, &G_(a, j));
      if constexpr (MC == Eigen::Dynamic) {
        if (M - a > 0) combine_rows(M - a, Pc_.data() + a, ld, idx, cf, nt, &G_(a, j));
      } else {
        constexpr int rest = MC % kRows;
        if (rest > 0) combine<(rest > 0 ? rest : 1)>(Pc_.data() + a, ld, idx, cf, nt, &G_(a, j));
      }
    }
    // S = Phi G (lower triangle; + sigma^2 I in the factorisation below)
    const double s2 = cfg_.torque_sigma * cfg_.torque_sigma;
    for (int b = 0; b < n; ++b)
      for (int a = b; a < n; ++a) {
        double v = 0.0;
        for (int i = a; i < n; ++i) v += phi_(a, i) * G(i, b);
        v += phi_(a, n + a) * G(n + a, b) + phi_(a, 2 * n + a) * G(2 * n + a, b);
        if (M == np) v += phi_.row(a).template tail<10>().dot(G.col(b).template tail<10>());
        S_(a, b) = v;
      }
    // S = L L^T in place (lower triangle; rejected unless every pivot is > 0) and, with it,
    // W^T = G L^-T (column j by forward substitution) and z = L^-1 r
    VecN z = uninitialised<VecN>(n);
    for (int j = 0; j < n; ++j) {
      double d = S_(j, j) + s2;
      for (int k = 0; k < j; ++k) d -= S_(j, k) * S_(j, k);
      if (d <= 0.0) return;
      d = std::sqrt(d);
      const double id = 1.0 / d;
      S_(j, j) = d;
      for (int a = j + 1; a < n; ++a) {
        double v = S_(a, j);
        for (int k = 0; k < j; ++k) v -= S_(a, k) * S_(j, k);
        S_(a, j) = v * id;
      }
      double* w = &G(0, j);
      double zj = r[j];
      for (int k = 0; k < j; ++k) {
        const double l = S_(j, k);
        const double* wk = &G(0, k);
        for (int a = 0; a < M; ++a) w[a] -= l * wk[a];
        zj -= l * z[k];
      }
      for (int a = 0; a < M; ++a) w[a] *= id;
      z[j] = zj * id;
    }
    last_chi2_ = z.squaredNorm();
    // a residual beyond 1e6 sigma (chi2 > 1e12, or not finite: a torque of 1e300) is no
    // measurement of a rigid body: rejected, or it would move x by as much (to 1e298)
    if (!(last_chi2_ <= 1e12)) {
      ++faulted_;
      return;
    }
    const BoundedMatrix<MC, 1, (MC == Eigen::Dynamic ? kMaxP : MC), 1> xn = x_.template head<MC>(M) + G * z;
    const double bound = Pc.diagonal().maxCoeff() + G.squaredNorm();
    if (!(xn.allFinite() && bound < 1e300)) return;  // (a non-finite W makes the bound NaN or inf)
    x_.template head<MC>(M) = xn;
    // the lower triangle of Pc -= W^T W, then mirrored (Pc stays exactly symmetric)
    const double* Wt = G_.data();  // column k of W^T: Wt + k P
    for (int b = 0; b < M; ++b) {
      double wb[max_joints_v<N>];
      for (int k = 0; k < n; ++k) wb[k] = Wt[b + k * ld];
      double* pc = &Pc_(0, b);
      for (int a = b; a < M; ++a) {
        double t = 0.0;
        for (int k = 0; k < n; ++k) t += Wt[a + k * ld] * wb[k];
        pc[a] -= t;
      }
    }
    for (int b = 0; b < M; ++b)
      for (int a = b + 1; a < M; ++a) Pc_(b, a) = Pc_(a, b);
  }

  /// Ends a pending detection: a load event at its detection time, or dropped (the payload
  /// block closed again if it was closed before). Returns whether it was an event.
  bool confirm(bool weighed) noexcept {
    pending_ = false;
    if (weighed) {
      last_event_time_ = pending_time_;
      if (events_ < kMaxEvents) event_time_[events_] = pending_time_;
      ++events_;
      return true;
    }
    ++rejected_;
    if (!pre_open_) {
      close_payload();
      x_.template segment<10>(payload_index()).setZero();
      payload_open_ = false;
    }
    return false;
  }

  void close_payload() noexcept {
    Pc_.template middleRows<10>(payload_index()).setZero();
    Pc_.template middleCols<10>(payload_index()).setZero();
  }
  void open_payload() noexcept {
    close_payload();
    const int kp = payload_index();
    Pc_.template block<10, 10>(kp, kp) = P0_.template segment<10>(kp).asDiagonal();
    payload_open_ = true;
  }

  SerialChain<N> model_;
  ChainData<N> data_;
  LoadIdentifierConfig cfg_;
  ChainParams<N> theta_k_;
  VecP P0_, x_;
  MatP Pc_;
  // sized (zero) by the constructor
  JointMat<N> C_;                                      ///< per-link columns Y_i theta_k,i
  JointRowsMat<N, 10> Yp_;                             ///< payload columns Y_N T
  Phi phi_;
  BoundedMatrix<P, N, kMaxP, max_joints_v<N>> G_;      ///< Pc Phi^T, then W^T
  JointMat<N> S_;
  VecN q_prev_, qd_prev_;
  bool have_prev_ = false, payload_open_ = false, seen_ = false;
  bool pending_ = false, pre_open_ = false;  ///< a detection awaiting confirmation; the block's state before it
  double pending_time_ = 0.0, pre_mass_ = 0.0, last_event_time_ = NAN;
  int rejected_ = 0;
  std::uint64_t k_ = 0, faulted_ = 0, stale_ = 0;
  int suspect_ = 0, quiet_ = 0, events_ = 0;
  double noise_ = 0.0, last_chi2_ = 0.0;
  double event_time_[kMaxEvents] = {};
};

}  // namespace adaptation
}  // namespace rac

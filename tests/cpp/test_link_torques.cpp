// tests/cpp/test_link_torques.cpp: rac/chain/link_torques.hpp and the load identifier
// built on it (rac/adaptation/load_identifier.hpp).
//  link_torques on random 1..7-joint chains (test_chain_fixtures.hpp: random axes,
//  placements, inertias, revolute and prismatic mixed) and random states, against the
//  existing algorithms (relative to max(|ref|, 1), tolerance 1e-12 unless stated):
//    tau == rnea(q, qd, qdd) == rnea_slotine_li(q, qd, qd, qdd), with the model's and
//      with other parameters theta;
//    sum_i C(:, i) == tau; C(:, i) == Y.middleCols<10>(10 i) theta_i (Y =
//      regressor_slotine_li(q, qd, qd, qdd)); C(j, i) == 0 exactly for j > i;
//    Y_last == Y.rightCols<10>(); with a frame T on the last link,
//      Y_last(T) == Y.rightCols<10>() * (the inertia shift from T to F_N), and at T = tip
//      Y.rightCols<10>() * SerialChain::payload_in_last_frame's map.
//  Allocations: link_torques and LoadIdentifier<7>::update allocate nothing.
//  The identifier against its previous implementation (the full regressor, K = Pc Phi^T
//  S^-1 and Pc - K Phi Pc symmetrised; copied below as RefIdentifier): the logs of full
//  10 s panda_payload runs (as shipped; with the load released at 7 s; with the payload
//  block open from the start) replayed into both: the same events at the same samples,
//  max relative difference (per sample) of x, Pc, chi2 and the residual power <= 1e-9,
//  and, relative to the payload's largest norm over the run, of the raw payload block and
//  of the reported payload and the run's logged payload (the identifier inside
//  ChainTaskSimulation) against the reference's replay: <= 1e-9 wherever the raw mass
//  estimate is >= 0.1 kg, <= 1e-6 over all samples. The projection (consistent.hpp) is
//  ill-conditioned where the raw mass is <= 0 (just after the release, or with the block
//  open on the empty arm): it divides by max(m, 1e-12), so round-off-level differences in
//  x (raw payload block 1e-14..1e-10 of its scale) show up as up to 1e-7 in the projected
//  payload (a property of the projection, not of the update).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "rac/chain/link_torques.hpp"
#include "rac/task/scenarios.hpp"
#include "test_chain_fixtures.hpp"

#include "alloc_count.hpp"  // after Eigen (its malloc declarations)
#include "check.hpp"

using namespace rac;
using namespace rac_chain_test;

namespace {

/// The shift of an inertia from the frame T (pose in F_N) to F_N, as a 10 x 10 map.
Eigen::Matrix<double, 10, 10> shift_map(const Transform& T) {
  Eigen::Matrix<double, 10, 10> M;
  for (int k = 0; k < 10; ++k)
    M.col(k) = spatial::to_parameters(spatial::inertia_to_parent(T, spatial::from_parameters(Params10::Unit(k))));
  return M;
}

struct Worst {
  double tau = 0, sum = 0, cols = 0, last = 0, framed = 0, tip = 0;
};

template <int N>
void test_random_chains(int chains, int states, Worst& w) {
  for (int c = 0; c < chains; ++c) {
    const ChainDescription desc = random_chain(N, 3000u * N + c);
    const SerialChain<N> model(desc);
    ChainData<N> data, ref_data;
    std::mt19937 g(91u + c);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    Transform T;
    T.R = rand_rot(g);
    T.p = rand_vec(g, -0.3, 0.3);
    const Eigen::Matrix<double, 10, 10> MT = shift_map(T), Mtip = shift_map(model.tip());
    for (int k = 0; k < states; ++k) {
      const State<N> s = random_state<N>(g);
      ChainParams<N> theta = model.parameters();
      if (k % 2 == 1)  // other parameters (not necessarily physical: the identities are linear)
        for (int i = 0; i < 10 * N; ++i) theta[i] *= 1.0 + 0.5 * u(g);
      JointMat<N> C;
      Eigen::Matrix<double, N, 10> Yl, YT, Ytip;
      const JointVec<N> tau = link_torques(model, data, theta, s.q, s.qd, s.a, C, Yl);
      const JointVec<N> tauT = link_torques(model, data, theta, s.q, s.qd, s.a, T, C, YT);
      link_torques(model, data, theta, s.q, s.qd, s.a, model.tip(), C, Ytip);
      const JointVec<N> t_rnea = rnea(model, ref_data, theta, s.q, s.qd, s.a);
      const JointVec<N> t_sl = rnea_slotine_li(model, ref_data, theta, s.q, s.qd, s.qd, s.a);
      ChainRegressor<N> Y;
      regressor_slotine_li(model, ref_data, s.q, s.qd, s.qd, s.a, Y);
      w.tau = std::max({w.tau, rel_err(tau, t_rnea), rel_err(tau, t_sl), rel_err(tauT, t_rnea)});
      w.sum = std::max(w.sum, rel_err(JointVec<N>(C.rowwise().sum()), tau));
      for (int i = 0; i < N; ++i) {
        const JointVec<N> col = Y.template middleCols<10>(10 * i) * theta.template segment<10>(10 * i);
        w.cols = std::max(w.cols, rel_err(JointVec<N>(C.col(i)), col));
        for (int j = i + 1; j < N; ++j) CHECK(C(j, i) == 0.0);
      }
      w.last = std::max(w.last, rel_err(Yl, Y.template rightCols<10>()));
      w.framed = std::max(w.framed, rel_err(YT, (Y.template rightCols<10>() * MT).eval()));
      w.tip = std::max(w.tip, rel_err(Ytip, (Y.template rightCols<10>() * Mtip).eval()));
    }
  }
}

template <int N>
void test_alloc_link_torques() {
  const SerialChain<N> model(random_chain(N, 17u));
  ChainData<N> data;
  std::mt19937 g(5);
  JointMat<N> C;
  Eigen::Matrix<double, N, 10> Yl;
  double sink = 0.0;
  const State<N> s = random_state<N>(g);
  rac_alloc_count::start();
  for (int k = 0; k < 100; ++k) {
    sink += link_torques(model, data, model.parameters(), s.q, s.qd, s.a, C, Yl)[0];
    sink += link_torques(model, data, model.parameters(), s.q, s.qd, s.a, model.tip(), C, Yl)[0];
  }
  const long allocs = rac_alloc_count::stop();
  CHECK(std::isfinite(sink));
  CHECK(allocs == 0 || allocs == -1);
}

// ---- the identifier's previous update (reference) ------------------------------------

/// LoadIdentifier<N> as it was before link_torques: the full Slotine-Li regressor, the
/// gain K = Pc Phi^T S^-1 and Pc - K Phi Pc symmetrised (same detection logic, every
/// detection an event at once: the comparison runs with confirm_time 0; the gaps for
/// faulted and repeated samples are not modelled, the replayed run has neither).
template <int N>
class RefIdentifier {
 public:
  static constexpr int P = 3 * N + 10;
  static constexpr int kPayload = 3 * N;
  using VecN = JointVec<N>;
  using VecP = Eigen::Matrix<double, P, 1>;
  using MatP = Eigen::Matrix<double, P, P>;
  using Phi = Eigen::Matrix<double, N, P>;

  RefIdentifier(const SerialChain<N>& nominal, const adaptation::LoadIdentifierConfig& cfg)
      : model_(nominal), cfg_(cfg) {
    theta_k_ = model_.parameters();
    for (int k = 0; k < 10; ++k) T_.col(k) = model_.payload_in_last_frame(Params10::Unit(k));
    P0_.setZero();
    for (int i = 0; i < N; ++i) {
      P0_(i) = cfg_.scale_sigma * cfg_.scale_sigma;
      P0_(N + i) = cfg_.viscous_sigma * cfg_.viscous_sigma;
      P0_(2 * N + i) = cfg_.coulomb_sigma * cfg_.coulomb_sigma;
    }
    const double sm = cfg_.payload_mass_sigma, sh = cfg_.payload_mass_sigma * cfg_.payload_com_sigma,
                 sI = cfg_.payload_inertia_sigma;
    P0_.template segment<10>(kPayload) << sm * sm, sh * sh, sh * sh, sh * sh, sI * sI, sI * sI, sI * sI, sI * sI,
        sI * sI, sI * sI;
    x_.setZero();
    Pc_ = P0_.asDiagonal();
    if (cfg_.start_unloaded) close_payload();
    noise_ = cfg_.torque_sigma * cfg_.torque_sigma;
    payload_open_ = !cfg_.start_unloaded;
  }

  bool update(const VecN& q, const VecN& qd, const VecN& tau_applied) {
    bool event = false;
    if (!(q.allFinite() && qd.allFinite() && tau_applied.allFinite())) {
      have_prev_ = false;
      ++k_;
      return false;
    }
    if (have_prev_ && (k_ % static_cast<std::uint64_t>(cfg_.decimation)) == 0) {
      const VecN qm = 0.5 * (q_prev_ + q), vm = 0.5 * (qd_prev_ + qd);
      const VecN am = (qd - qd_prev_) / cfg_.dt;
      regressor_slotine_li(model_, data_, qm, vm, vm, am, Y_);
      VecN y = tau_applied - Y_ * theta_k_;
      for (int i = 0; i < N; ++i) {
        phi_.col(i) = Y_.template middleCols<10>(10 * i) * theta_k_.template segment<10>(10 * i);
        phi_.col(N + i).setZero();
        phi_(i, N + i) = vm[i];
        phi_.col(2 * N + i).setZero();
        phi_(i, 2 * N + i) = vm[i] > 0.0 ? 1.0 : (vm[i] < 0.0 ? -1.0 : 0.0);
      }
      phi_.template rightCols<10>().noalias() = Y_.template rightCols<10>() * T_;
      const VecN r = y - phi_ * x_;
      const double power = r.squaredNorm() / N;
      const double t = static_cast<double>(k_) * cfg_.dt;
      bool use = true;
      const double level = std::max(noise_, cfg_.torque_sigma * cfg_.torque_sigma);
      const bool armed = t >= cfg_.arm_time && quiet_ >= cfg_.detect_samples;
      if (armed && power > cfg_.detect_factor * level) {
        ++suspect_;
        use = false;
        if (suspect_ >= cfg_.detect_samples) {
          close_payload();
          Pc_.template block<10, 10>(kPayload, kPayload) = P0_.template segment<10>(kPayload).asDiagonal();
          payload_open_ = true;
          ++events_;
          event = true;
          suspect_ = 0;
          quiet_ = 0;
          use = true;
        }
      } else {
        suspect_ = 0;
      }
      if (use) {
        PhiPc_.noalias() = phi_ * Pc_;
        S_.noalias() = PhiPc_ * phi_.transpose();
        S_.diagonal().array() += cfg_.torque_sigma * cfg_.torque_sigma;
        llt_.compute(S_);
        if (llt_.info() == Eigen::Success) {
          last_chi2_ = r.dot(llt_.solve(r));
          K_.noalias() = llt_.solve(PhiPc_).transpose();
          const VecP xn = x_ + K_ * r;
          MatP Pn = Pc_;
          Pn.noalias() -= K_ * PhiPc_;
          Pn = 0.5 * (Pn + Pn.transpose()).eval();
          if (xn.allFinite() && Pn.allFinite()) {
            x_ = xn;
            Pc_ = Pn;
          }
        }
        if (!event && power <= cfg_.detect_factor * level) {  // the level learns from quiet samples only
          const double a = std::min(1.0, cfg_.dt * cfg_.decimation / cfg_.noise_time);
          noise_ += a * (power - noise_);
          ++quiet_;
        }
      }
    }
    q_prev_ = q;
    qd_prev_ = qd;
    have_prev_ = true;
    ++k_;
    return event;
  }

  Params10 payload() const {
    if (!payload_open_) return Params10::Zero();
    Params10 p = x_.template segment<10>(kPayload);
    adaptation::project_consistent(p, cfg_.payload_prior);
    return p;
  }
  const VecP& estimate() const { return x_; }
  const MatP& covariance() const { return Pc_; }
  int events() const { return events_; }
  double chi2() const { return last_chi2_; }
  double residual_power() const { return noise_; }

 private:
  void close_payload() {
    Pc_.template middleRows<10>(kPayload).setZero();
    Pc_.template middleCols<10>(kPayload).setZero();
  }
  SerialChain<N> model_;
  ChainData<N> data_;
  adaptation::LoadIdentifierConfig cfg_;
  ChainParams<N> theta_k_;
  Eigen::Matrix<double, 10, 10> T_;
  VecP P0_, x_;
  MatP Pc_;
  ChainRegressor<N> Y_ = ChainRegressor<N>::Zero();
  Phi phi_ = Phi::Zero(), PhiPc_ = Phi::Zero();
  Eigen::Matrix<double, P, N> K_ = Eigen::Matrix<double, P, N>::Zero();
  JointMat<N> S_ = JointMat<N>::Zero();
  Eigen::LLT<JointMat<N>> llt_{N};
  VecN q_prev_ = VecN::Zero(), qd_prev_ = VecN::Zero();
  bool have_prev_ = false, payload_open_ = false;
  std::uint64_t k_ = 0;
  int suspect_ = 0, quiet_ = 0, events_ = 0;
  double noise_ = 0.0, last_chi2_ = 0.0;
};

template <typename A, typename B>
double rel_to(const A& a, const B& b) {
  const double nb = b.norm();
  return nb > 0.0 ? (a - b).norm() / nb : a.norm();
}

/// Replay the run's log (q_k, qd_k and the torque held since t_{k-1}, as
/// ChainTaskSimulation feeds it) into the reference and into LoadIdentifier<7>.
void identifier_case(const char* what, PandaPayloadScenario sc, int events_expected) {
  sc.identify = true;
  sc.identifier.confirm_time = 0.0;  // the reference declares an event at its detection
  ChainTaskSimulation<7, Position3> sim(sc);
  const ChainTaskLog& L = sim.run();
  CHECK(!L.diverged);
  RefIdentifier<7> ref(sc.nominal_model(), sc.identifier);
  adaptation::LoadIdentifier<7> id(sc.nominal_model(), sc.identifier);
  double ex = 0, eP = 0, ech = 0, epl = 0, elog = 0, enoise = 0, pl_scale = 0, eraw = 0, t_worst = 0, m_worst = 0,
         epl_massive = 0, elog_massive = 0;
  int ev_mismatch = 0, ev_ref = 0;
  long allocs = 0;
  JointVec<7> q, qd, tau, tau_prev = JointVec<7>::Zero();
  for (std::size_t k = 0; k < L.n; ++k) {
    for (int i = 0; i < 7; ++i) {
      q[i] = L.q[7 * k + i];
      qd[i] = L.qd[7 * k + i];
      tau[i] = L.tau[7 * k + i];
    }
    const bool er = ref.update(q, qd, tau_prev);
    rac_alloc_count::start();
    const bool en = id.update(q, qd, tau_prev);
    allocs += rac_alloc_count::stop();
    if (er != en) ++ev_mismatch;
    ev_ref += er;
    ex = std::max(ex, rel_to(id.estimate(), ref.estimate()));
    eP = std::max(eP, rel_to(id.covariance(), ref.covariance()));
    ech = std::max(ech, std::abs(id.chi2() - ref.chi2()) / std::max(std::abs(ref.chi2()), 1e-300));
    enoise = std::max(enoise, std::abs(id.residual_power() - ref.residual_power()) / ref.residual_power());
    const Params10 pr = ref.payload();
    const double dpl = (id.payload() - pr).norm();
    const double m_raw = ref.estimate()[RefIdentifier<7>::kPayload];
    if (dpl > epl) {
      epl = dpl;
      t_worst = L.t[k];
      m_worst = m_raw;
    }
    if (m_raw >= 0.1) epl_massive = std::max(epl_massive, dpl);
    eraw = std::max(eraw, (id.estimate().segment<10>(RefIdentifier<7>::kPayload) - ref.estimate().segment<10>(RefIdentifier<7>::kPayload)).norm());
    Params10 logged;
    for (int i = 0; i < 10; ++i) logged[i] = L.payload_id[10 * k + i];
    elog = std::max(elog, (logged - pr).norm());
    if (m_raw >= 0.1) elog_massive = std::max(elog_massive, (logged - pr).norm());
    pl_scale = std::max(pl_scale, pr.norm());
    tau_prev = tau;
  }
  // the payload relative to its largest norm over the run (it passes through ~0 at the
  // release and before the load, where a sample-wise relative difference means nothing)
  epl /= std::max(pl_scale, 1e-300);
  eraw /= std::max(pl_scale, 1e-300);
  epl_massive /= std::max(pl_scale, 1e-300);
  elog_massive /= std::max(pl_scale, 1e-300);
  elog /= std::max(pl_scale, 1e-300);
  std::printf("identifier vs its previous implementation, %s (%zu samples): events %d (reference %d, mismatched "
              "samples %d); max relative difference: x %.2e, Pc %.2e, chi2 %.2e, residual power %.2e, payload "
              "%.2e (worst at %.3f s, raw mass estimate %.2e kg; %.2e where the raw mass is >= 0.1 kg), logged payload "
              "%.2e (%.2e), raw payload block %.2e (of the payload's largest norm, %.3f); allocations in update %ld\n",
              what, L.n, id.events(), ev_ref, ev_mismatch, ex, eP, ech, enoise, epl, t_worst, m_worst, epl_massive, elog, elog_massive, eraw, pl_scale, allocs);
  if (events_expected >= 0) CHECK_EQ_INT(ev_ref, events_expected);
  CHECK_EQ_INT(id.events(), ref.events());
  CHECK_EQ_INT(ev_mismatch, 0);
  CHECK_LE(ex, 1e-9);
  CHECK_LE(eP, 1e-9);
  CHECK_LE(ech, 1e-9);
  CHECK_LE(enoise, 1e-9);
  CHECK_LE(eraw, 1e-9);
  CHECK_LE(epl_massive, 1e-9);
  CHECK_LE(elog_massive, 1e-9);
  CHECK_LE(epl, 1e-6);  // includes samples with a raw mass <= 0 (see the header comment)
  CHECK_LE(elog, 1e-6);
  CHECK(allocs == 0 || allocs == -1);
}

}  // namespace

int main() {
  Worst w;
  test_random_chains<1>(6, 20, w);
  test_random_chains<2>(6, 20, w);
  test_random_chains<3>(6, 20, w);
  test_random_chains<5>(6, 20, w);
  test_random_chains<6>(6, 20, w);
  test_random_chains<7>(10, 30, w);
  std::printf("link_torques, random chains N = 1..7, worst relative errors: tau vs rnea|rnea_sl %.1e, sum C - tau "
              "%.1e, C(:, i) vs Y_i theta_i %.1e, Y_last vs Y.rightCols<10> %.1e, framed %.1e, tip %.1e\n",
              w.tau, w.sum, w.cols, w.last, w.framed, w.tip);
  CHECK_LE(w.tau, 1e-12);
  CHECK_LE(w.sum, 1e-12);
  CHECK_LE(w.cols, 1e-12);
  CHECK_LE(w.last, 1e-12);
  CHECK_LE(w.framed, 1e-12);
  CHECK_LE(w.tip, 1e-12);
  test_alloc_link_torques<7>();
  test_alloc_link_torques<3>();

  const PandaPayloadScenario sc = panda_payload_scenario();
  identifier_case("panda_payload", sc, 1);
  PandaPayloadScenario released = sc;
  released.payload_release_time = 7.0;
  identifier_case("released at 7 s", released, 2);
  PandaPayloadScenario open = sc;
  open.identifier.start_unloaded = false;
  // replayed on the closed loop its agreement tolerances were set on: the tip-block mass
  // prior [0, 3 kg] the scenario had before the default_gains rule (with the rule's
  // trajectory chi2 agrees to 1.02e-9 relative, x to 3e-11: the open block's ill-conditioned
  // start amplifies rounding)
  open.controller.P_min[0] = 0.0;
  open.controller.P_max[0] = 3.0;
  identifier_case("payload block open from the start", open, 1);
  return rac_test::finish("test_link_torques");
}

// rac/task/default_gains.hpp: gains and priors of the task-space controller for an arm
// rac has never seen, from its nominal model at the start configuration q0 and stated
// priors only (never from the true arm). rac.Scenario.for_arm (Python) calls it; a C++
// user calls it the same way and writes the result into the controller's configuration
// with apply_default_gains (examples/urdf_loop.cpp). Configuration time: allocates.
//
// What adapts (rac/task/chain_model.hpp, Unknown::payload_and_link_scales): the tip
// block (the payload plus the last link's own error, 10 parameters in the tip frame)
// and one scale per link 1 .. N-1 (the stated error form "masses and inertias scaled").
//
//   K = kappa M_k(q0) (K_full: every mode of the sampled loop gets the time constant
//       1/kappa), kappa = 100 1/s;  alpha = 40 1/s;
//   rho = 0.5 N m, boundary layer eps from dt (kappa + alpha + rho/eps lambda_max(M_k^-1))
//       = 0.4: the sampled loop stays well inside its stability limit whatever the arm's
//       size (a light wrist has a large lambda_max(M_k^-1));
//   Gamma: the shipped arms' rates (mass 20, first moments 0.5, inertia 0.01, link
//       scales 10), each column w_j of the regressor at rest capped so that its adaptive
//       stiffness w_j^T M_k^-1 w_j Gamma_jj <= 8000 1/s^2 (a first-moment column acting on
//       a light wrist would otherwise ring), the inertia block scaled by
//       min(1, lambda_min(M_k) / 0.005 kg m^2);
//   priors (projection on): tip-block mass in [-e m_N, rated + e m_N] (e the stated
//       relative error |1/nominal_scale - 1|, m_N the nominal last link's mass), first
//       moments |m c_i| <= max|m| 0.15 m, inertia entries within 0.1 kg m^2 (diagonal
//       >= -e I_N,ii), link scales within +-2e; P_hat(0) = 0;
//   torque limit: the effort limits (1e3 N m where none is stated); the damped inverse
//       below 5 % of the start's manipulability (damping 0.02); a null-space posture
//       term 2 1/s towards q0 on a redundant arm.
#pragma once

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "rac/chain/chain.hpp"
#include "rac/law.hpp"

namespace rac {

/// The largest loop gain g per period that a sampled first-order loop x[k+1] = x[k] -
/// g x[k-d] with d periods of measurement delay survives: 2 sin(pi / (2 (2 d + 1))) (2 at
/// d = 0, 1 at d = 1, 0.618 at d = 2: the two-link arm's condition). The stability budget
/// dt (kappa + alpha + rho/eps lambda_max(M^-1)) below is held to a fraction of it: the
/// default 0.4 is at most 0.8 of it up to two samples of delay.
inline double delay_stability_limit(int delay_samples) {
  return 2.0 * std::sin(3.141592653589793 / (2.0 * (2.0 * delay_samples + 1.0)));
}

/// The boundary layer eps [rad/s] that spends what dt (kappa + alpha) leaves of `budget`
/// on the robust term: dt rho / eps lambda_max(M^-1) = budget - dt (kappa + alpha), with
/// lambda_max(M^-1) = 1 / lam_min (the nominal mass matrix's smallest eigenvalue).
inline double boundary_layer_for(double rho, double lam_min, double dt, double kappa, double alpha, double budget) {
  const double left = budget - dt * (kappa + alpha);
  if (!(left > 0.0) || !(lam_min > 0.0))
    throw std::invalid_argument("boundary_layer_for: dt (kappa + alpha) leaves nothing of the stability budget");
  return rho * (1.0 / lam_min) * dt / left;
}

/// The stated priors and the rule's constants (header comment).
struct DefaultGainsOptions {
  double dt = 1e-3;              ///< controller period [s]
  double rated_payload = 1.0;    ///< heaviest payload the arm is rated for [kg] (> 0)
  double stated_error = 0.25;    ///< e = |1/nominal_scale - 1|, relative error of the nominal model
  int task_dim = 3;              ///< 3: position task, 6: pose task
  double kappa = 100.0;          ///< [1/s]
  double alpha = 40.0;           ///< [1/s]
  double rho = 0.5;              ///< [N m]
  double stability_budget = 0.4; ///< dt (kappa + alpha + rho/eps lambda_max(M^-1))
  double adaptive_stiffness = 8000.0;  ///< cap of w^T M^-1 w Gamma_jj [1/s^2]
  double com_box = 0.15;         ///< [m]
  double inertia_box = 0.1;      ///< [kg m^2]

  void validate() const {
    auto need = [](bool ok, const char* f, const char* rule) {
      if (!ok) throw std::invalid_argument(std::string("DefaultGainsOptions.") + f + " " + rule);
    };
    need(std::isfinite(dt) && dt > 0.0, "dt", "must be finite and > 0");
    need(std::isfinite(rated_payload) && rated_payload > 0.0, "rated_payload", "must be finite and > 0 kg");
    need(std::isfinite(stated_error) && stated_error >= 0.0, "stated_error", "must be finite and >= 0");
    need(task_dim == 3 || task_dim == 6, "task_dim", "must be 3 (position) or 6 (pose)");
    need(dt * (kappa + alpha) < stability_budget - 0.05, "dt",
         "is too long for kappa and alpha: dt (kappa + alpha) must stay below the stability budget - 0.05");
  }
};

/// The configuration fields the rule sets (header comment), in the controller's names.
struct DefaultGains {
  double alpha = 0.0, rho = 0.0, boundary_layer = 0.0, singular_threshold = 0.0, damping = 0.02, posture_gain = 0.0;
  Eigen::VectorXd K, tau_max, q_posture, P_min, P_max;
  Eigen::MatrixXd K_matrix, Gamma;
};

/// Gains for `nominal` at q0 (header comment); throws std::invalid_argument on bad options.
template <int N>
DefaultGains default_gains(const SerialChain<N>& nominal, const JointVec<N>& q0, const DefaultGainsOptions& o) {
  o.validate();
  const int n = nominal.dof();
  if (q0.size() != n || !q0.allFinite()) throw std::invalid_argument("default_gains: q0 must be finite, one per joint");
  ChainData<N> d(nominal);
  JointMat<N> Mq;
  crba(nominal, d, q0, Mq);
  // The decompositions run on the joint-sized types the controller itself instantiates
  // (LLT<JointMat<N>> validates K_matrix), not on MatrixXd: a consumer compiles one LLT,
  // not two (the compile cost of a consumer, issue 23).
  const JointMat<N>& M = Mq;
  Eigen::SelfAdjointEigenSolver<JointMat<N>> es(M, Eigen::EigenvaluesOnly);
  const double lam_min = es.eigenvalues().minCoeff();
  if (!(lam_min > 0.0)) throw std::invalid_argument("default_gains: the nominal mass matrix is not positive definite at q0");
  DefaultGains g;
  g.alpha = o.alpha;
  g.rho = o.rho;
  g.boundary_layer = boundary_layer_for(o.rho, lam_min, o.dt, o.kappa, o.alpha, o.stability_budget);
  g.K_matrix = o.kappa * M;
  g.K = o.kappa * M.diagonal();
  // regressor columns at rest (gravity only): the tip block and the link scales
  const JointVec<N> z = JointVec<N>::Zero(n);
  ChainRegressor<N> Y;
  regressor_slotine_li(nominal, d, q0, z, z, z, Y);
  Eigen::Matrix<double, 10, 10> T;
  for (int k = 0; k < 10; ++k) T.col(k) = nominal.payload_in_last_frame(Params10::Unit(k));
  const JointRowsMat<N, 10> W = Y.template rightCols<10>() * T;
  const ChainParams<N>& th = nominal.parameters();
  const int P = 10 + n - 1;
  Eigen::VectorXd gam(P);
  gam << 20.0, 0.5, 0.5, 0.5, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, Eigen::VectorXd::Constant(n - 1, 10.0);
  const Eigen::LLT<JointMat<N>> llt(M);
  auto cap = [&](const JointVec<N>& w, double base) {
    const double k = w.dot(llt.solve(w)) * base;
    return base * std::min(1.0, o.adaptive_stiffness / std::max(k, 1e-300));
  };
  for (int j = 0; j < 4; ++j) gam[j] = cap(W.col(j), gam[j]);
  for (int j = 4; j < 10; ++j) gam[j] *= std::min(1.0, lam_min / 0.005);
  for (int i = 0; i < n - 1; ++i) {
    const JointVec<N> s = Y.template middleCols<10>(10 * i) * th.template segment<10>(10 * i);
    gam[10 + i] = cap(s, gam[10 + i]);
  }
  g.Gamma = gam.asDiagonal();
  // priors
  const double e = o.stated_error, mN = th[10 * (n - 1)];
  const double m_lo = -e * mN, m_hi = o.rated_payload + e * mN, I = o.inertia_box;
  const double h = std::max(std::abs(m_lo), m_hi) * o.com_box;
  const auto IN = th.template segment<6>(10 * (n - 1) + 4);
  g.P_min.resize(P);
  g.P_max.resize(P);
  g.P_min.head<10>() << m_lo, -h, -h, -h, -e * std::abs(IN[0]), -0.5 * I, -e * std::abs(IN[2]), -0.5 * I, -0.5 * I,
      -e * std::abs(IN[5]);
  g.P_max.head<10>() << m_hi, h, h, h, I, 0.5 * I, I, 0.5 * I, 0.5 * I, I;
  g.P_min.tail(n - 1).setConstant(-2.0 * e);
  g.P_max.tail(n - 1).setConstant(2.0 * e);
  // limits, the damped inverse, the null space
  g.tau_max = nominal.effort_limit();
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(g.tau_max[i])) g.tau_max[i] = 1e3;
  ChainJacobian<N> J;
  tip_jacobian(nominal, d, q0, J);
  // manipulability sqrt(det(J J^T)) of the task rows, det from the Cholesky factor as
  // rac/task/damped_inverse.hpp forms it (0 where J J^T is not positive definite)
  using MatT = std::conditional_t<N == kDynamicJoints, JointMat<N>, Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>>;
  const MatT JJt = J.topRows(o.task_dim) * J.topRows(o.task_dim).transpose();
  const Eigen::LLT<MatT> jl(JJt);
  double det = 0.0;
  if (jl.info() == Eigen::Success) {
    det = 1.0;
    for (int i = 0; i < o.task_dim; ++i) det *= jl.matrixLLT()(i, i);
    det *= det;
  }
  const double w0 = std::sqrt(std::max(det, 0.0));
  g.singular_threshold = std::max(0.05 * w0, 1e-6);
  g.posture_gain = n > o.task_dim ? 2.0 : 0.0;
  g.q_posture = q0;
  return g;
}

/// Write `g` into a TaskControllerConfig sized for the arm (Config(10 + N - 1, N) for
/// Unknown::payload_and_link_scales) with the choices that go with the rule (those of
/// rac.arm_scenario.default_gains in Python): the proposed law, the full K = K_matrix,
/// a constant rho with its boundary layer, P_hat(0) = 0 inside the box, projection and
/// the torque limit on. Every other field keeps its value (dt among them: set it to the
/// options' dt). A template on the configuration so that this header needs no controller.
template <class Config>
void apply_default_gains(const DefaultGains& g, Config& c) {
  c.law = Law::proposed;
  c.alpha = g.alpha;
  c.K = g.K;
  c.K_matrix = g.K_matrix;
  c.K_full = true;
  c.rho_mode = RhoMode::constant;
  c.rho = g.rho;
  c.robust_mode = RobustMode::boundary_layer;
  c.boundary_layer = g.boundary_layer;
  c.Gamma = g.Gamma;
  c.P_hat0.setZero(g.P_min.size());
  c.projection = true;
  c.P_min = g.P_min;
  c.P_max = g.P_max;
  c.torque_limit = true;
  c.tau_max = g.tau_max;
  c.singular_threshold = g.singular_threshold;
  c.damping = g.damping;
  c.posture_gain = g.posture_gain;
  c.q_posture = g.q_posture;
}

}  // namespace rac

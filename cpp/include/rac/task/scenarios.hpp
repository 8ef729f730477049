// rac/task/scenarios.hpp: the task scenarios of issue 10, configured at run time
// (allowed to allocate: numeric IK, workspace check, gains):
//
//  - panda_payload: the Panda (7 joints, fingers locked, tip = flange panda_link8)
//    tracks a circle of radius 0.15 m at 1 rad/s in a plane tilted 30 degrees from
//    the horizontal, from an initial task error of 20 mm (at rest); nominal model =
//    URDF masses and inertias x 0.8 (the stated 20 % error); joint friction (viscous
//    0.2 N m s/rad, Coulomb 0.3 N m, plus the URDF's damping); a 2 kg payload, centre
//    of mass 5 cm out of the flange, attached at t = 4 s without telling the
//    controller, which adapts the payload's 10 parameters. 1 kHz, 10 s, 3-D position
//    task with a null-space posture term. The load identifier
//    (rac/adaptation/load_identifier.hpp) runs beside it and weighs the payload: it
//    learns the arm's link scales and joint friction while the arm is empty, detects the
//    load event from its own prediction error, and estimates the payload from then on.
//  - ur5_pose: the UR5 (tip tool0) tracks the pose path (a 0.1 m circle, 1 rad/s,
//    plus +-15 degrees about a horizontal axis at 1 rad/s, tool pointing down) with
//    an unknown 1.5 kg tool (CoM 4 cm out) attached from the start; nominal = URDF
//    x 0.8; the same friction; 6-D pose task. The load identifier weighs the tool from
//    the start (no load event: start_unloaded false), prior [0, 5 kg].
//
// Gains come from the nominal model and stated priors only, never from the truth:
//   K_i = kappa * M_k,ii(q0) (UR5), or the full K = kappa * M_k(q0) (Panda: M far from
//   diagonal), time constant 1/kappa
//   payload prior: m in [-e m_N, rated + e m_N] (rated: the Panda's 3 kg, the UR5's 5 kg; the
//   tip block carries the last link's own error too; default_gains.hpp), |c| box 0.15 m,
//   inertia box; P_hat(0) = 0 (no payload assumed).
//   load identifier priors (both; the UR5's mass interval [0, 5 kg]): link scale errors std 0.5 (the stated 20 %,
//   x 2.5), friction std 1 N m s/rad and 1 N m, payload mass std 3 kg with the same
//   [0, 3 kg] interval and 0.15 m CoM box, torque residual std 0.1 N m; it runs on every
//   second period (500 Hz).
// torque limit = the URDF effort limits (a missing limit: 1e3 N m, rac::kDefaultEffort).
// The true arm is integrated by one RK4 step per 1 ms period (substeps = 1): against 16
// substeps the joint trajectory of the 10 s run differs by at most 4.9e-6 rad (Panda)
// and 6.3e-6 rad (UR5); 2 substeps give 4.8e-7 and 7.7e-7 rad at twice the cost (the
// stiffest mode, Coulomb tanh on the lightest joint, has h |lambda| near 1.5 < 2.78,
// RK4's stability limit). Set substeps for a finer plant.
#pragma once

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "rac/task/chain_simulation.hpp"
#include "rac/task/default_gains.hpp"
#include "rac/task/setup.hpp"
#include "rac/task/pose.hpp"
#include "rac/task/position3.hpp"
#include "rac/task/robots/panda.hpp"
#include "rac/task/robots/ur5.hpp"

namespace rac {

/// The tip block's mass interval of rac/task/default_gains.hpp (the one rule): the block
/// carries the payload and the last link's own error, so [-e m_N, rated + e m_N] with e =
/// |1/nominal_scale - 1| and m_N the nominal last link's mass (a bound at the rated
/// payload alone saturated inside the rated range: 3 kg on the Panda reached 1.013 mm).
template <int N>
inline void tip_block_mass_prior(double rated, const SerialChain<N>& nominal, double nominal_scale,
                                 Eigen::Ref<Eigen::VectorXd> lo, Eigen::Ref<Eigen::VectorXd> hi) {
  const double e = std::abs(1.0 / nominal_scale - 1.0), mN = nominal.parameters()[10 * (nominal.dof() - 1)];
  lo[0] = -e * mN;
  hi[0] = rated + e * mN;
}

/// Payload box prior: m in [0, m_max], h = m c with |c_i| <= c_max, I_ii in [0, I_max],
/// |I_ij| <= I_max / 2.
inline void payload_box(double m_max, double c_max, double I_max, Eigen::Ref<Eigen::VectorXd> lo,
                        Eigen::Ref<Eigen::VectorXd> hi) {
  lo << 0.0, -m_max * c_max, -m_max * c_max, -m_max * c_max, 0.0, -0.5 * I_max, 0.0, -0.5 * I_max, -0.5 * I_max, 0.0;
  hi << m_max, m_max * c_max, m_max * c_max, m_max * c_max, I_max, 0.5 * I_max, I_max, 0.5 * I_max, 0.5 * I_max,
      I_max;
}

using PandaPayloadScenario = ChainTaskScenario<7, Position3>;
using Ur5PoseScenario = ChainTaskScenario<6, Pose6>;

/// Gains of the scenarios from the nominal model at q0 (header comment).
template <int N, class Config>
inline void nominal_gains(const SerialChain<N>& nominal, const JointVec<N>& q0, double kappa, Config& c) {
  ChainData<N> d(nominal);
  JointMat<N> Mk;
  crba(nominal, d, q0, Mk);
  c.K = kappa * Mk.diagonal();
  c.K_matrix = kappa * Mk;
}

inline PandaPayloadScenario panda_payload_scenario() {
  PandaPayloadScenario sc;
  sc.name = "panda_payload";
  sc.arm = robots::panda();
  const SerialChain<7> truth(sc.arm);
  sc.nominal_scale = 0.8;
  sc.unknown = Unknown::payload;
  sc.path.centre = Eigen::Vector3d(0.45, 0.0, 0.45);
  sc.path.radius = 0.15;
  sc.path.omega = 1.0;
  sc.path.normal = Eigen::Vector3d(0.0, -std::sin(M_PI / 6), std::cos(M_PI / 6));  // tilted 30 deg about x
  JointVec<7> ready;
  ready << 0.0, -M_PI / 4, 0.0, -3 * M_PI / 4, 0.0, M_PI / 2, M_PI / 4;
  const Eigen::Vector3d e0 = 0.020 * Eigen::Vector3d(1.0, -1.0, 1.0).normalized();
  sc.q0 = initial_configuration(truth, sc.path, e0, ready, false, "panda_payload");
  sc.qd0.setZero();
  sc.friction.viscous.setConstant(0.2);
  sc.friction.coulomb.setConstant(0.3);
  sc.payload_enabled = true;
  sc.payload_time = 4.0;
  sc.payload = box_payload(2.0, Eigen::Vector3d(0.0, 0.0, 0.05), Eigen::Vector3d(0.08, 0.08, 0.08));
  sc.duration = 10.0;
  sc.substeps = 1;

  auto& c = sc.controller;
  c = PandaPayloadScenario::Config(10);
  c.law = Law::proposed;
  c.dt = 1e-3;
  c.alpha = 40.0;
  nominal_gains(truth.scaled(sc.nominal_scale), sc.q0, 100.0, c);
  c.K_full = true;  // M(q0) far from diagonal (header of TaskControllerConfig)
  c.rho_mode = RhoMode::constant;
  c.rho = 0.5;
  c.robust_mode = RobustMode::boundary_layer;
  c.boundary_layer = 0.5;
  c.Gamma.setZero();
  c.Gamma.diagonal() << 20.0, 0.5, 0.5, 0.5, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01;
  c.P_hat0.setZero();
  c.projection = true;
  payload_box(3.0, 0.15, 0.1, c.P_min, c.P_max);
  tip_block_mass_prior(3.0, truth.scaled(sc.nominal_scale), sc.nominal_scale, c.P_min, c.P_max);
  c.torque_limit = true;
  c.tau_max = effort_or_default(truth);
  c.singular_threshold = 0.005;
  c.damping = 0.02;
  c.posture_gain = 2.0;
  c.q_posture = sc.q0;

  sc.identify = true;
  auto& id = sc.identifier;
  id.dt = c.dt;
  id.decimation = 2;  // weighs at 500 Hz: half the cost; the event 10 ms later, the same 2.00 kg
  id.payload_prior.mass_lo = 0.0;
  id.payload_prior.mass_hi = 3.0;
  id.payload_prior.com_lo.setConstant(-0.15);
  id.payload_prior.com_hi.setConstant(0.15);
  return sc;
}

inline Ur5PoseScenario ur5_pose_scenario() {
  Ur5PoseScenario sc;
  sc.name = "ur5_pose";
  sc.arm = robots::ur5();
  const SerialChain<6> truth(sc.arm);
  sc.nominal_scale = 0.8;
  sc.unknown = Unknown::payload;
  sc.path.centre = Eigen::Vector3d(0.45, 0.1, 0.3);
  sc.path.radius = 0.1;
  sc.path.omega = 1.0;
  sc.path.normal = Eigen::Vector3d::UnitZ();
  Eigen::Matrix3d down;
  down << 1, 0, 0, 0, -1, 0, 0, 0, -1;  // tool z along -z of the base
  sc.path.R0 = down;
  sc.path.axis = Eigen::Vector3d::UnitX();
  sc.path.amplitude = 15.0 * M_PI / 180.0;
  sc.path.omega_o = 1.0;
  JointVec<6> seed;
  seed << 0.0, -M_PI / 2, M_PI / 2, -M_PI / 2, -M_PI / 2, 0.0;
  const Eigen::Vector3d e0 = 0.010 * Eigen::Vector3d(1.0, 1.0, -1.0).normalized();
  sc.q0 = initial_configuration(truth, sc.path, e0, seed, true, "ur5_pose");
  sc.qd0.setZero();
  sc.friction.viscous.setConstant(0.2);
  sc.friction.coulomb.setConstant(0.3);
  sc.payload_enabled = true;
  sc.payload_time = 0.0;  // the tool is there from the start, unknown to the controller
  sc.payload = box_payload(1.5, Eigen::Vector3d(0.0, 0.0, 0.04), Eigen::Vector3d(0.06, 0.06, 0.08));
  sc.duration = 10.0;
  sc.substeps = 1;
  sc.orientation_logged = true;

  auto& c = sc.controller;
  c = Ur5PoseScenario::Config(10);
  c.law = Law::proposed;
  c.dt = 1e-3;
  c.alpha = 40.0;
  nominal_gains(truth.scaled(sc.nominal_scale), sc.q0, 150.0, c);
  c.rho_mode = RhoMode::constant;
  c.rho = 0.5;
  c.robust_mode = RobustMode::boundary_layer;
  // eps from the stability budget at two samples of measurement delay, 0.9 x 0.618
  // (default_gains.hpp: delay_stability_limit): the earlier 0.05 spent 0.93 of the
  // 0.618 and rang under a two-sample delay (0.114 N m/sample on the wrist).
  {
    const SerialChain<6> nom = truth.scaled(sc.nominal_scale);
    ChainData<6> d(nom);
    JointMat<6> M;
    crba(nom, d, sc.q0, M);
    const double lam_min = Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>>(M, Eigen::EigenvaluesOnly)
                               .eigenvalues()
                               .minCoeff();
    c.boundary_layer = boundary_layer_for(c.rho, lam_min, c.dt, 150.0, c.alpha, 0.9 * delay_stability_limit(2));
  }
  c.Gamma.setZero();
  c.Gamma.diagonal() << 20.0, 0.5, 0.5, 0.5, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01;
  c.P_hat0.setZero();
  c.projection = true;
  payload_box(5.0, 0.15, 0.1, c.P_min, c.P_max);
  tip_block_mass_prior(5.0, truth.scaled(sc.nominal_scale), sc.nominal_scale, c.P_min, c.P_max);
  c.torque_limit = true;
  c.tau_max = effort_or_default(truth);
  c.singular_threshold = 1e-4;
  c.damping = 0.02;

  // the load identifier weighs the tool, there from the start (start_unloaded false),
  // against the rated payload's prior; it reads what the controller reads and does not
  // change the run
  sc.identify = true;
  auto& id = sc.identifier;
  id.dt = c.dt;
  id.decimation = 2;
  id.start_unloaded = false;
  id.payload_prior.mass_lo = 0.0;
  id.payload_prior.mass_hi = 5.0;
  id.payload_prior.com_lo.setConstant(-0.15);
  id.payload_prior.com_hi.setConstant(0.15);
  return sc;
}

/// The composite law on the Panda (issue 21): every link's 10 parameters adapted
/// (Unknown::all_links, P = 70) by tracking plus the filtered-torque prediction error
/// (rac/adaptation/composite.hpp on ChainModel's torque_model, rac/chain/
/// momentum_regressor.hpp), with a constant torque, viscous and Coulomb term per joint,
/// on panda_payload's circle with a null-space multi-sine (J (I - J^+ J) = 0 keeps it out
/// of the task), no payload, no parameter box, 60 s. What a real Panda can run: joint i's
/// amplitude a_i = min(0.6 d_i, 0.5 v_i / w_i), d_i the start's distance to the nearer
/// position limit, v_i the URDF velocity limit, w_i = 0.91 .. 3.71 rad/s; every joint
/// stays inside its position and velocity limits (tested: |qd_i| <= 0.74 v_i).
/// The prior, from the nominal model only (URDF x 0.8): each link parameter within
/// range_i of its nominal value, range = 0.5 |theta_k,i| plus 0.05 m_k,i for a first
/// moment and 0.0025 m_k,i for an inertia entry (the nominal says 0 for many of them);
/// Gamma_i = gamma range_i^2 with gamma = 0.02 1/s (the two-link `tuned` rule: each
/// parameter crosses its range at the same normalised rate), joint terms gamma x 1;
/// kappa = 1000, filter 20 rad/s, bounded-gain forgetting 0.5 1/s (the two-link
/// `identify`'s), k_0 = 1e3; the prediction rows gated at 3 v_c = 0.15 rad/s
/// (rac/task/controller.hpp: the Coulomb column's shape is a guess near reversals; the
/// plant's friction is tanh(qd / 0.02), the controller's tanh(qd / 0.05)). What it
/// identifies: the base parameters (rac/chain/base_parameters.hpp) of theta_k + P_hat
/// against the truth's, tests/cpp/test_chain_dynamic_loops.cpp and docs/adaptation.md.
inline PandaPayloadScenario panda_identify_scenario() {
  PandaPayloadScenario sc = panda_payload_scenario();
  sc.name = "panda_identify";
  sc.payload_enabled = false;
  sc.identify = false;
  sc.unknown = Unknown::all_links;
  sc.duration = 60.0;
  auto& c = sc.controller;
  const SerialChain<7> nom = sc.nominal_model();
  const ChainParams<7> th = nom.parameters();
  c.resize_parameters(70);
  c.projection = false;
  Eigen::Matrix<double, 70, 1> range;
  for (int i = 0; i < 7; ++i) {
    const double m = th[10 * i];
    range[10 * i] = 0.5 * m;
    for (int k = 1; k < 4; ++k) range[10 * i + k] = 0.5 * std::abs(th[10 * i + k]) + 0.05 * m;
    for (int k = 4; k < 10; ++k) range[10 * i + k] = 0.5 * std::abs(th[10 * i + k]) + 0.0025 * m;
  }
  constexpr double gamma = 0.02;
  c.Gamma.setZero();
  c.Gamma.diagonal() = gamma * range.cwiseProduct(range);
  c.estimator = Estimator::composite;
  c.prediction_bandwidth = 20.0;
  c.prediction_gain = 1000.0;
  c.gain_update = adaptation::GainUpdate::bounded_forgetting;
  c.forgetting = 0.5;
  c.gain_bound = 1e3;
  c.Gamma_joint.setConstant(gamma);
  c.joint_max.setConstant(10.0);
  c.prediction_gate_velocity = 3.0 * c.coulomb_velocity;
  c.posture_omega << 0.91, 1.19, 1.61, 2.03, 2.59, 3.01, 3.71;
  for (int i = 0; i < 7; ++i) {
    const double d = std::min(sc.q0[i] - nom.lower()[i], nom.upper()[i] - sc.q0[i]);
    c.posture_amplitude[i] = std::min(0.6 * d, 0.5 * nom.velocity_limit()[i] / c.posture_omega[i]);
  }
  return sc;
}

}  // namespace rac

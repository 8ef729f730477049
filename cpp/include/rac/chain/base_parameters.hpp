// rac/chain/base_parameters.hpp: the identifiable (base) parameters of a chain.
//
// Configuration time (allocates): stack Y_sl(q, qd, v, a) on `samples` random
// states (seeded std::mt19937, deterministic: q uniform in [-pi, pi] or in the
// prismatic joint's limits clipped to [-1, 1], qd, v, a uniform in [-1, 1]) into W
// (samples N x 10N), and factor W P = Q R by column-pivoted Householder QR with the
// rank threshold `tol` (relative to the largest pivot). The first r pivots are the
// independent columns (listed in ascending order), the rest dependent; K_d solves
// W_i K_d = W_d (least squares, exact to round-off since rank W = r), so that
//   Y theta = Y_i theta_i + Y_d theta_d = Y_i (theta_i + K_d theta_d),
//   theta_b = theta_i + K_d theta_d   (r values),   Y_b = Y(:, independent).
// Real time (noexcept, no allocation): to_base(theta) and regressor(Y, Y_b) write
// into fixed-capacity Eigen matrices (BaseVec, BaseRegressor: dynamic size, maximum
// size 10N, no heap). Entries of K_d below 1e-12 max|K_d| are set to zero.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include <Eigen/QR>

#include "rac/chain/regressor.hpp"

namespace rac {

template <int N>
class BaseParameters {
 public:
  static constexpr int kFull = per_joint_v<N, 10>;          ///< 10 N (kDynamicJoints: see full())
  static constexpr int kMaxFull = max_per_joint_v<N, 10>;   ///< its storage bound
  using BaseVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxFull, 1>;
  using BaseRegressor = Eigen::Matrix<double, N, Eigen::Dynamic, 0, max_joints_v<N>, kMaxFull>;
  using DepMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxFull, kMaxFull>;

  /// Throws std::invalid_argument unless samples >= 10 and 0 < tol < 1.
  explicit BaseParameters(const SerialChain<N>& model, int samples = 50, unsigned seed = 1, double tol = 1e-9) {
    if (samples < 10) throw std::invalid_argument("BaseParameters: samples must be >= 10 (got " + std::to_string(samples) + ")");
    if (!(tol > 0.0 && tol < 1.0)) throw std::invalid_argument("BaseParameters: tol must be in (0, 1)");
    std::mt19937 g(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const int N_ = model.dof(), kFull_ = 10 * N_;
    n_ = N_;
    full_ = kFull_;
    Eigen::MatrixXd W(samples * N_, kFull_);
    ChainData<N> data(model);
    ChainRegressor<N> Y;
    for (int k = 0; k < samples; ++k) {
      JointVec<N> q(N_), qd(N_), v(N_), a(N_);
      for (int i = 0; i < N_; ++i) {
        if (model.is_revolute(i)) {
          q[i] = 3.14159265358979323846 * u(g);
        } else {
          const double lo = std::max(model.lower()[i], -1.0), hi = std::min(model.upper()[i], 1.0);
          q[i] = lo + 0.5 * (u(g) + 1.0) * (hi - lo);
        }
        qd[i] = u(g);
        v[i] = u(g);
        a[i] = u(g);
      }
      regressor_slotine_li(model, data, q, qd, v, a, Y);
      W.middleRows(k * N_, N_) = Y;
    }
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(W);
    qr.setThreshold(tol);
    rank_ = static_cast<int>(qr.rank());
    std::vector<int> piv(qr.colsPermutation().indices().data(), qr.colsPermutation().indices().data() + kFull_);
    independent_.assign(piv.begin(), piv.begin() + rank_);
    dependent_.assign(piv.begin() + rank_, piv.end());
    std::sort(independent_.begin(), independent_.end());
    std::sort(dependent_.begin(), dependent_.end());
    Eigen::MatrixXd Wi(W.rows(), rank_), Wd(W.rows(), kFull_ - rank_);
    for (int c = 0; c < rank_; ++c) Wi.col(c) = W.col(independent_[c]);
    for (int c = 0; c < kFull_ - rank_; ++c) Wd.col(c) = W.col(dependent_[c]);
    Eigen::MatrixXd K = Wi.colPivHouseholderQr().solve(Wd);
    const double kmax = K.size() ? K.cwiseAbs().maxCoeff() : 0.0;
    for (Eigen::Index i = 0; i < K.size(); ++i)
      if (std::abs(K.data()[i]) < 1e-12 * kmax) K.data()[i] = 0.0;
    Kd_ = K;
    residual_ = (Wd.size() ? (Wi * K - Wd).norm() / std::max(1.0, Wd.norm()) : 0.0);
    for (int c = 0; c < kFull_; ++c) idx_[c] = c < rank_ ? independent_[c] : 0;
    for (int c = 0; c < kFull_ - rank_; ++c) dep_idx_[c] = dependent_[c];
  }

  int rank() const noexcept { return rank_; }
  int full() const noexcept { return full_; }
  const std::vector<int>& independent() const noexcept { return independent_; }
  const std::vector<int>& dependent() const noexcept { return dependent_; }
  const DepMatrix& K_d() const noexcept { return Kd_; }
  /// |W_i K_d - W_d| / max(1, |W_d|) on the samples (how exactly the map holds).
  double residual() const noexcept { return residual_; }

  /// The r x 10N matrix P with theta_b = P theta (configuration time).
  Eigen::MatrixXd map() const {
    Eigen::MatrixXd P = Eigen::MatrixXd::Zero(rank_, full_);
    for (int c = 0; c < rank_; ++c) P(c, independent_[c]) = 1.0;
    for (int c = 0; c < full_ - rank_; ++c) P.col(dependent_[c]) = Kd_.col(c);
    return P;
  }

  /// theta_b = theta_i + K_d theta_d.
  void to_base(const ChainParams<N>& theta, BaseVec& tb) const noexcept {
    tb.resize(rank_);
    for (int c = 0; c < rank_; ++c) tb[c] = theta[idx_[c]];
    const int nd = full_ - rank_;
    for (int c = 0; c < nd; ++c) {
      const double td = theta[dep_idx_[c]];
      if (td != 0.0) tb += td * Kd_.col(c);
    }
  }

  /// Y_b = Y(:, independent): Y_b theta_b == Y theta.
  void regressor(const ChainRegressor<N>& Y, BaseRegressor& Yb) const noexcept {
    Yb.resize(n_, rank_);
    for (int c = 0; c < rank_; ++c) Yb.col(c) = Y.col(idx_[c]);
  }

 private:
  int rank_ = 0, n_ = 0, full_ = 0;
  std::vector<int> independent_, dependent_;
  std::array<int, kMaxFull> idx_{}, dep_idx_{};
  DepMatrix Kd_;
  double residual_ = 0.0;
};

}  // namespace rac

// rac/adaptation/composite.hpp: composite adaptation (Slotine & Li, Automatica 25(4),
// 1989; "Applied Nonlinear Control", 1991, sec. 8.8 and 9.3): the gradient law driven by
// the tracking error plus the prediction error of the filtered torque model of
// rac/adaptation/filtered_regressor.hpp,
//
//   eps     = y_f - W_f P_hat                    (y_f = h * tau - W_f theta_k: the part of
//                                                  the filtered torque the estimate must explain)
//   m^2     = 1 + nu |W_f|_F^2                   (normalisation; nu = 0: none)
//   P_hat'  = Gamma (d(|s|) W^T s + kappa W_f^T eps / m^2 - l(|s|) (P_hat - P_0))
//   Gamma'  = lambda(t) Gamma - kappa Gamma W_f^T W_f Gamma / m^2,  i.e. d(Gamma^-1)/dt =
//             kappa W_f^T W_f / m^2 - lambda(t) Gamma^-1,
//             lambda(t) = lambda_0 (1 - |Gamma|_F / k_0)     (bounded-gain forgetting)
//             or Gamma' = 0                                  (constant gain)
//   G'      = W_f^T W_f                          (Gram matrix of the prediction regressor)
//
// then P_hat is clipped to the box. With V = s^T M s / 2 + P~^T Gamma^-1 P~ / 2 (plus
// the task term of eq. 28) the tracking parts cancel as in the gradient law and the
// prediction part adds -kappa |W_f P~|^2 / m^2 <= 0 (without unmodelled torque), so the
// estimate converges wherever the path excites: P~ -> 0 along the directions in which
// the Gram matrix G grows (its eigenvectors with large eigenvalues are the
// identifiable combinations; its condition number is the excitation metric of
// rac/adaptation/excitation.hpp). The bounded-gain forgetting keeps Gamma between
// bounds (0 < Gamma <= k_0 in norm) so that the law neither stops adapting nor winds up.
// With kappa = 0 and a constant gain this is the gradient law of gradient.hpp.
// Discretisation at the controller period dt: the tracking and leakage parts by explicit
// Euler (as the gradient law); the prediction part, linear in P_hat and stiff when
// dt kappa Gamma W_f^T W_f is not small, by backward Euler,
//     P_hat += dt k Gamma W_f^T S^-1 eps,  S = 1 + dt k W_f Gamma W_f^T,  k = kappa / m^2,
// which is stable for any gain; the gain by its exact information update
//     Gamma <- (Gamma^-1 + dt k W_f^T W_f)^-1 (1 + dt lambda(t))   (positive definite).
#pragma once

#include <algorithm>
#include <Eigen/Cholesky>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "rac/adaptation/gradient.hpp"
#include "rac/joint_count.hpp"

namespace rac {
namespace adaptation {

/// How the gain Gamma evolves in the composite law.
enum class GainUpdate : int {
  constant = 0,            ///< Gamma fixed at its configured value
  bounded_forgetting = 1,  ///< least-squares gain with bounded-gain forgetting
};

/// X <- S^-1 X for a symmetric positive definite N x N matrix S (its lower triangle is
/// read), by Eigen's pivoted LDLT. For N = 2 the factorisation and the solve are written
/// out with the operations of Eigen's LDLT (pivot on the larger diagonal, L10 = S10 / D0,
/// D1 = S11 - L10 (D0 L10); x = P^T L^-T D^+ L^-1 P b, D^+ zeroing a pivot below the
/// smallest normal double), in the same order, so the result is Eigen's to the last bit
/// (tests/cpp/test_adaptation.cpp): Eigen solves a matrix right-hand side with its
/// blocked triangular solver, ~1 k instructions for 2 x 12. A zero or non-finite pivot
/// takes Eigen's own path.
template <class MatS, class MatX>
inline void symmetric_solve_in_place(const MatS& S, MatX& X) noexcept {
  if constexpr (MatS::RowsAtCompileTime == 2) {
    double d0 = S(0, 0), d1 = S(1, 1);
    const bool swap = std::abs(d1) > std::abs(d0);
    if (swap) std::swap(d0, d1);
    if (std::abs(d0) > 0.0 && std::isfinite(d0)) {
      const double l10 = S(1, 0) / d0;
      d1 -= l10 * (d0 * l10);
      constexpr double tiny = std::numeric_limits<double>::min();
      const bool z0 = !(std::abs(d0) > tiny), z1 = !(std::abs(d1) > tiny);
      for (int c = 0; c < X.cols(); ++c) {
        double x0 = X(0, c), x1 = X(1, c);
        if (swap) std::swap(x0, x1);
        x1 -= l10 * x0;
        x0 = z0 ? 0.0 : x0 / d0;
        x1 = z1 ? 0.0 : x1 / d1;
        x0 -= l10 * x1;
        if (swap) std::swap(x0, x1);
        X(0, c) = x0;
        X(1, c) = x1;
      }
      return;
    }
  }
  const Eigen::LDLT<MatS> ldlt(S);
  ldlt.solveInPlace(X);
}

/// N joints, P parameters; either may be Eigen::Dynamic with storage for MaxN, MaxP
/// inline (the sizes are then Config::Gamma's and the arguments'; no heap).
template <int N, int P, int MaxN = N, int MaxP = P>
class CompositeLaw {
 public:
  using VecP = ParamVec<P, MaxP>;
  /// P x P: fixed for a fixed P; for P = Dynamic on the heap, sized once by configure()
  /// (156 x 156 inline would exceed Eigen's stack bound, EIGEN_STACK_ALLOCATION_LIMIT),
  /// never resized by update() or reset().
  using MatP = std::conditional_t<P == Eigen::Dynamic, Eigen::MatrixXd, ParamMat<P, MaxP>>;
  using MatNP = BoundedMatrix<N, P, MaxN, MaxP>;
  using VecN = BoundedMatrix<N, 1, MaxN, 1>;
  static constexpr int kN1 = N == Eigen::Dynamic ? Eigen::Dynamic : N + 1;
  static constexpr int kP1 = P == Eigen::Dynamic ? Eigen::Dynamic : P + 1;
  using MatPN1 = BoundedMatrix<P, kN1, MaxP, MaxN + 1>;   // [Gamma r, Gamma W_f^T]
  using MatN1P = BoundedMatrix<N, kP1, MaxN, MaxP + 1>;   // [eps, (Gamma W_f^T)^T]
  using MatNN = BoundedMatrix<N, N, MaxN, MaxN>;

  struct Config {
    MatP Gamma = identity_or_empty<MatP>();  ///< initial (or constant) gain, symmetric positive semi-definite
    double prediction_gain = 1.0;   ///< kappa [1/(N m)^2 per unit drive]; 0 = gradient law
    double normalisation = 0.0;     ///< nu >= 0
    GainUpdate gain_update = GainUpdate::constant;
    double forgetting = 1.0;        ///< lambda_0 [1/s]
    double gain_bound = 1e3;        ///< k_0: bound on |Gamma|_F
    RobustModification modification;
    ParameterBox<P, MaxP> box;
    VecP center = zero_or_empty<VecP>();  ///< P_0 of the leakage

    void validate(const std::string& where) const {
      auto need = [&](bool ok, const char* name, const char* rule) {
        if (!ok) throw std::invalid_argument(where + name + " " + rule);
      };
      need(Gamma.allFinite(), "Gamma", "must be finite");
      need(std::isfinite(prediction_gain) && prediction_gain >= 0.0, "prediction_gain", "must be finite and >= 0");
      need(std::isfinite(normalisation) && normalisation >= 0.0, "prediction_normalisation", "must be finite and >= 0");
      const int g = static_cast<int>(gain_update);
      need(g == 0 || g == 1, "gain_update", "must be constant or bounded_forgetting");
      need(std::isfinite(forgetting) && forgetting >= 0.0, "forgetting", "must be finite and >= 0");
      need(std::isfinite(gain_bound) && gain_bound > 0.0, "gain_bound", "must be finite and > 0");
      if (gain_update == GainUpdate::bounded_forgetting)
        need(Gamma.norm() <= gain_bound, "gain_bound", "must be >= |Gamma|_F (the initial gain)");
      modification.validate(where);
      box.validate(where);
      need(center.allFinite(), "center", "must be finite");
      need(Gamma.rows() == Gamma.cols() && center.size() == Gamma.rows() && box.lo.size() == Gamma.rows(), "Gamma",
           "center and box must have one size");
    }
  };

  CompositeLaw() = default;
  explicit CompositeLaw(const Config& c) noexcept { configure(c); }
  void configure(const Config& c) noexcept {
    cfg_ = c;
    reset();
  }
  /// Gain back to its configured value, Gram matrix cleared.
  void reset() noexcept {
    Gamma_ = cfg_.Gamma;
    p_ = static_cast<int>(Gamma_.rows());
    if constexpr (MatP::SizeAtCompileTime == Eigen::Dynamic) {
      gram_.resize(p_, p_);
      T_.resize(p_, p_);
    }
    // The parameters with gain: row or column of Gamma not zero. The others keep a zero
    // row and column under every update (their terms are exact zeros) and are skipped.
    n_gain_ = 0;
    for (int i = 0; i < p_; ++i)
      if (!(Gamma_.row(i).array() == 0.0).all() || !(Gamma_.col(i).array() == 0.0).all()) gain_rows_[n_gain_++] = i;
    gram_.setZero();
    gram_time_ = 0.0;
    last_eps_.setZero();  // sized by the first update (N = Dynamic)
  }

  /// One period. W, s: tracking regressor and variable; W_f, y_f: filtered regressor and
  /// the filtered torque less the known model's part. `freeze` skips everything.
  ///
  /// Cost (issue 24): every product is written for the fixed N x P sizes it has. Eigen
  /// sends a fixed-size product whose rows + cols + depth exceed 20 (here 11 + 11 + 2)
  /// to its blocked GEMM/GEMV kernels (packing, blocking), which cost ~10 k instructions
  /// per update at P = 11; here Gamma [r, W_f^T] is one pass over Gamma's columns, the
  /// N x N system is factored and solved in place (symmetric_solve_2 for N = 2: the
  /// operations of Eigen's LDLT, in the same order), and the symmetric Gamma and Gram
  /// matrix are updated on their upper triangle and mirrored. Rows of Gamma that are
  /// zero (parameters with no gain, e.g. viscous friction in `tuned`) stay zero under
  /// the update and are skipped: gain_rows_ lists the others.
  UpdateInfo update(VecP& P_hat, const MatNP& W, const VecN& s, const MatNP& W_f, const VecN& y_f, double dt,
                    bool freeze = false) noexcept {
    UpdateInfo info;
    last_eps_.noalias() = y_f - W_f * P_hat;
    if (freeze) {
      info.frozen = true;
      return info;
    }
    const double n = s.norm();
    const double d = cfg_.modification.dead_zone_factor(n);
    info.dead = d == 0.0 && cfg_.modification.dead_zone > 0.0;
    const double inv_m2 = 1.0 / (1.0 + cfg_.normalisation * W_f.squaredNorm());
    const double k = cfg_.prediction_gain * inv_m2;
    VecP r = W.transpose() * s;
    if (d != 1.0) r *= d;
    const double l = cfg_.modification.leak(n);
    if (l != 0.0) r -= l * (P_hat - cfg_.center);
    if (k == 0.0) {
      P_hat.noalias() += dt * gamma_times(r);
    } else {
      // Gamma r and Gamma W_f^T in one pass over Gamma's columns with gain.
      MatPN1 GR(p_, W_f.rows() + 1);
      gamma_times_cols(r, W_f, GR);
      P_hat.noalias() += dt * GR.col(0);
      // Prediction part by backward Euler (it is linear in P_hat and stiff when Gamma
      // W_f^T W_f dt is large): P+ = P + dt k Gamma W_f^T S^-1 eps, S = 1 + dt k W_f Gamma W_f^T.
      const MatPN GWt = last_cols<N>(GR, W_f.rows());
      MatNN S = (dt * k) * (W_f * GWt);
      S.diagonal().array() += 1.0;
      // X = S^-1 [eps_now, GWt^T] (N x (1 + P)), one factorisation.
      MatN1P X(W_f.rows(), p_ + 1);
      X.col(0).noalias() = y_f - W_f * P_hat;
      last_cols<P>(X, p_) = GWt.transpose();
      symmetric_solve_in_place(S, X);
      const VecN x0 = X.col(0);
      P_hat.noalias() += (dt * k) * (GWt * x0);
      if (cfg_.gain_update == GainUpdate::bounded_forgetting) {
        // Information update Gamma+ = (Gamma^-1 + dt k W_f^T W_f)^-1 (matrix inversion
        // lemma: stays positive definite), then forgetting (1 + dt lambda(t)), then the
        // symmetric part (rounding).
        // T is formed whole: its norm is Eigen's reduction over all P x P entries, as
        // before; the symmetric part 0.5 (f T + f T^T) is formed on the upper triangle
        // and mirrored (the same sums: addition commutes).
        MatP& T = T_;
        T = Gamma_ - (dt * k) * GWt.lazyProduct(last_cols<P>(X, p_));
        const double lam = cfg_.forgetting * std::max(0.0, 1.0 - T.norm() / cfg_.gain_bound);
        const double f = 1.0 + dt * lam;
        for (int j = 0; j < p_; ++j) {
          for (int i = 0; i < j; ++i) Gamma_(j, i) = Gamma_(i, j) = 0.5 * (T(i, j) * f + T(j, i) * f);
          Gamma_(j, j) = 0.5 * (T(j, j) * f + T(j, j) * f);
        }
      }
    }
    info.projected = cfg_.box.clamp(P_hat);

    // Gram matrix: upper triangle, each entry dt (sum_n W_f(n, i) W_f(n, j)), mirrored.
    for (int j = 0; j < p_; ++j) {
      for (int i = 0; i < j; ++i) gram_(j, i) = gram_(i, j) += dt * W_f.col(i).dot(W_f.col(j));
      gram_(j, j) += dt * W_f.col(j).squaredNorm();
    }
    gram_time_ += dt;
    return info;
  }

  const MatP& gain() const noexcept { return Gamma_; }        ///< current Gamma
  const MatP& gram() const noexcept { return gram_; }         ///< integral of W_f^T W_f dt
  double gram_time() const noexcept { return gram_time_; }    ///< [s] integrated
  const VecN& prediction_error() const noexcept { return last_eps_; }  ///< eps of the last update [N m]
  const Config& config() const noexcept { return cfg_; }

 private:
  // The last C columns of m (C fixed: a fixed-size block, as before the sizes were
  // generalised, so that fixed-size results stay bitwise; C = Dynamic: c columns).
  template <int C, class Mt>
  static auto last_cols(Mt& m, Eigen::Index c) noexcept {
    if constexpr (C == Eigen::Dynamic)
      return m.rightCols(c);
    else
      return m.template rightCols<C>();
  }
  // Gamma v, over the columns with gain (Gamma's column j times v_j).
  VecP gamma_times(const VecP& v) const noexcept {
    VecP out = VecP::Zero(p_);
    for (int b = 0; b < n_gain_; ++b) {
      const int j = gain_rows_[b];
      out.noalias() += Gamma_.col(j) * v[j];
    }
    return out;
  }
  // [Gamma r, Gamma W_f^T] (P x (1 + N)) in one pass over the columns with gain.
  void gamma_times_cols(const VecP& r, const MatNP& W_f, MatPN1& out) const noexcept {
    out.setZero();
    for (int b = 0; b < n_gain_; ++b) {
      const int j = gain_rows_[b];
      BoundedMatrix<1, kN1, 1, MaxN + 1> w(1, W_f.rows() + 1);
      w << r[j], W_f.col(j).transpose();
      out.noalias() += Gamma_.col(j) * w;
    }
  }

  using MatPN = BoundedMatrix<P, N, MaxP, MaxN>;
  Config cfg_;
  int p_ = P == Eigen::Dynamic ? 0 : P;  // parameter count (Gamma's size)
  int gain_rows_[MaxP] = {};
  int n_gain_ = 0;
  MatP Gamma_ = identity_or_empty<MatP>();
  MatP gram_ = zero_or_empty<MatP>();
  MatP T_ = zero_or_empty<MatP>();  // the gain update's workspace (P x P: too large for the stack at P = 156)
  double gram_time_ = 0.0;
  VecN last_eps_ = zero_or_empty<VecN>();
};

}  // namespace adaptation
}  // namespace rac

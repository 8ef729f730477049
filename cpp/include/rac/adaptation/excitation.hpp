// rac/adaptation/excitation.hpp: how well a run excites the parameters.
//
// The Gram matrix of a regressor W(t) over [0, T],  G = integral of W^T W dt  (P x P),
// measures what the data can tell about each combination of parameters: for a unit
// direction v, v^T G v is the energy of the torque that combination produces. A least
// squares (or composite) estimate converges along the eigenvectors of G whose
// eigenvalues grow; the condition number  kappa(G) = lambda_max / lambda_min  says how
// unevenly (kappa = inf: some combination is not identifiable at all). Directions with
// lambda_i >= lambda_max / kappa_max are the "identifiable combinations" (kappa_max a
// stated threshold, 1e4 by default). Accumulation is one rank-N update per period
// (noexcept, no allocation); the eigen-analysis is for after the run.
#pragma once

#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>

namespace rac {
namespace adaptation {

template <int N, int P>
class ExcitationMonitor {
 public:
  using MatP = Eigen::Matrix<double, P, P>;
  using MatNP = Eigen::Matrix<double, N, P>;

  void reset() noexcept {
    G_.setZero();
    time_ = 0.0;
  }
  void add(const MatNP& W, double dt) noexcept {
    G_.noalias() += dt * (W.transpose() * W);
    time_ += dt;
  }
  const MatP& gram() const noexcept { return G_; }
  double time() const noexcept { return time_; }

  /// lambda_max / lambda_min of G (inf when lambda_min <= 0).
  static double condition(const MatP& G) noexcept {
    Eigen::SelfAdjointEigenSolver<MatP> es(G, Eigen::EigenvaluesOnly);
    const double lo = es.eigenvalues()[0], hi = es.eigenvalues()[P - 1];
    return lo > 0.0 ? hi / lo : std::numeric_limits<double>::infinity();
  }
  double condition() const noexcept { return condition(G_); }

 private:
  MatP G_ = MatP::Zero();
  double time_ = 0.0;
};

}  // namespace adaptation
}  // namespace rac

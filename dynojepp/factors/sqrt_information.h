// Square roots of information matrices for the estimation factors.
#ifndef DYNOJEPP_FACTORS_SQRT_INFORMATION_H_
#define DYNOJEPP_FACTORS_SQRT_INFORMATION_H_

#include "Eigen/Cholesky"
#include "Eigen/Core"

namespace dynojepp {

// S with S^T S = covariance^{-1} (S = L^{-1} for covariance = L L^T, lower
// triangular L), so that |S e|^2 is the Mahalanobis norm of e. Returns false
// (S untouched) if the covariance is not symmetric positive definite.
template <int N>
bool SqrtInformation(const Eigen::Matrix<double, N, N>& covariance,
                     Eigen::Matrix<double, N, N>* sqrt_info) {
  if (!covariance.allFinite()) return false;
  if ((covariance - covariance.transpose()).norm() > 1e-9 * covariance.norm())
    return false;
  const Eigen::LLT<Eigen::Matrix<double, N, N>> llt(covariance);
  if (llt.info() != Eigen::Success) return false;
  const Eigen::Matrix<double, N, N> L = llt.matrixL();
  *sqrt_info = L.template triangularView<Eigen::Lower>().solve(
      Eigen::Matrix<double, N, N>::Identity());
  return true;
}

}  // namespace dynojepp

#endif  // DYNOJEPP_FACTORS_SQRT_INFORMATION_H_

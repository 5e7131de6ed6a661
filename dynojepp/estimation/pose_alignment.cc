#include "dynojepp/estimation/pose_alignment.h"

#include <algorithm>
#include <cmath>

#include "Eigen/Cholesky"
#include "Eigen/Eigenvalues"

namespace dynojepp {
namespace {

// Ceres' HuberLoss(a): rho(s) = s for s <= a^2, 2 a sqrt(s) - a^2 beyond;
// the IRLS weight is rho'(s).
double Huber(double s, double a) {
  return s <= a * a ? s : 2.0 * a * std::sqrt(s) - a * a;
}
double HuberWeight(double s, double a) {
  return s <= a * a ? 1.0 : a / std::sqrt(s);
}

SE3d Normalized(SE3d X) {
  X.rotation().normalize();
  return X;
}

Vector6d PriorResidual(const SE3d& X,
                       const SE3d& X_prior,
                       const Matrix6d& prior_sqrt_info) {
  return prior_sqrt_info * (X_prior.inverse() * X).Log();
}

}  // namespace

double AlignmentCost(const std::vector<AlignmentPoint>& points,
                     const SE3d& X,
                     const SE3d& X_prior,
                     const Matrix6d& prior_sqrt_info,
                     double huber_threshold) {
  const SE3d X_inv = X.inverse();
  double cost = 0.0;
  for (const AlignmentPoint& p : points) {
    const Eigen::Vector3d r = p.sqrt_info * (X_inv * p.m_world - p.z_body);
    cost += Huber(r.squaredNorm(), huber_threshold);
  }
  cost += PriorResidual(X, X_prior, prior_sqrt_info).squaredNorm();
  return 0.5 * cost;
}

PoseAlignment AlignPose(const std::vector<AlignmentPoint>& points,
                        const SE3d& X_prior,
                        const Matrix6d& prior_sqrt_info,
                        const PoseAlignmentOptions& options) {
  PoseAlignment out;
  out.T_world_body = X_prior;
  out.num_points = static_cast<int>(points.size());
  const double a = options.huber_threshold;
  if (out.num_points < options.min_points) {
    out.reason = "too few points";
    return out;
  }
  bool finite = X_prior.translation().allFinite() &&
                X_prior.rotation().coeffs().allFinite() &&
                prior_sqrt_info.allFinite() && std::isfinite(a) && a > 0.0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const AlignmentPoint& p : points) {
    finite = finite && p.m_world.allFinite() && p.z_body.allFinite() &&
             p.sqrt_info.allFinite();
    mean += p.m_world;
  }
  if (!finite) {
    out.reason = "non-finite input";
    return out;
  }
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const AlignmentPoint& p : points)
    scatter += (p.m_world - mean) * (p.m_world - mean).transpose();
  scatter /= static_cast<double>(points.size());
  // Ascending eigenvalues: [1] is the second largest variance.
  const Eigen::Vector3d variances =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter).eigenvalues();
  if (!(variances[1] >= options.min_spread * options.min_spread)) {
    out.reason = "degenerate point spread";
    return out;
  }

  SE3d X = X_prior;
  double cost = AlignmentCost(points, X, X_prior, prior_sqrt_info, a);
  out.initial_cost = cost;
  const bool has_prior = prior_sqrt_info.squaredNorm() > 0.0;
  for (int it = 0; it < options.max_iterations; ++it) {
    // Normal equations of the reweighted problem at X. Point residual
    // r = S (X^{-1} m - z); with X Exp(delta), p = X^{-1} m moves by
    // -rho + p x phi to first order: d r / d delta = S [-I, [p]_x].
    Matrix6d H = Matrix6d::Zero();
    Vector6d g = Vector6d::Zero();
    const SE3d X_inv = X.inverse();
    Eigen::Matrix<double, 3, 6> J;
    for (const AlignmentPoint& p : points) {
      const Eigen::Vector3d p_body = X_inv * p.m_world;
      const Eigen::Vector3d r = p.sqrt_info * (p_body - p.z_body);
      const double w = HuberWeight(r.squaredNorm(), a);
      J.leftCols<3>() = -p.sqrt_info;
      J.rightCols<3>() = p.sqrt_info * internal::Hat(p_body);
      H.noalias() += w * J.transpose() * J;
      g.noalias() += w * J.transpose() * r;
    }
    if (has_prior) {
      const Vector6d r0 = PriorResidual(X, X_prior, prior_sqrt_info);
      Matrix6d Jp;
      for (int c = 0; c < 6; ++c) {
        constexpr double h = 1e-6;
        Vector6d d = Vector6d::Zero();
        d[c] = h;
        Jp.col(c) =
            (PriorResidual(X * SE3d::Exp(d), X_prior, prior_sqrt_info) -
             PriorResidual(X * SE3d::Exp(-d), X_prior, prior_sqrt_info)) /
            (2.0 * h);
      }
      H.noalias() += Jp.transpose() * Jp;
      g.noalias() += Jp.transpose() * r0;
    }
    const Eigen::LDLT<Matrix6d> ldlt(H);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) break;
    Vector6d delta = -ldlt.solve(g);
    if (!delta.allFinite()) break;
    ++out.iterations;
    bool improved = false;
    for (int halving = 0; halving < 8; ++halving, delta *= 0.5) {
      const SE3d candidate = Normalized(X * SE3d::Exp(delta));
      const double c =
          AlignmentCost(points, candidate, X_prior, prior_sqrt_info, a);
      if (std::isfinite(c) && c < cost) {
        X = candidate;
        cost = c;
        improved = true;
        break;
      }
    }
    if (!improved || delta.cwiseAbs().maxCoeff() < options.step_tolerance)
      break;
  }
  if (!(cost < out.initial_cost)) {
    out.reason = "no decrease of the cost";
    out.final_cost = out.initial_cost;
    return out;
  }
  out.T_world_body = X;
  out.aligned = true;
  out.final_cost = cost;
  const SE3d X_inv = X.inverse();
  for (const AlignmentPoint& p : points) {
    const Eigen::Vector3d r = p.sqrt_info * (X_inv * p.m_world - p.z_body);
    if (r.squaredNorm() <= a * a) ++out.num_inliers;
  }
  return out;
}

}  // namespace dynojepp

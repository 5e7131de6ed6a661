// Robust alignment of one pose to known 3D points: the Estimator's
// initialisation of a new frame (issue #8, README "Performance").
//
// Given points whose world coordinates m_i are already estimated and their
// measurements z_i in the body frame of an unknown pose X = T_world_body,
// AlignPose minimises, starting from X_prior,
//   E(X) = 1/2 sum_i rho(|S_i (X^{-1} m_i - z_i)|^2)
//        + 1/2 |S_p Log(X_prior^{-1} X)|^2
// with rho Ceres' HuberLoss(huber_threshold): the static point factors of the
// frame (factors/static_point_factor.h) with the points held constant, plus
// an optional prior (the odometry factor with the previous pose held
// constant; S_p = 0: none). It is iteratively reweighted Gauss-Newton on the
// right perturbation X Exp(delta) (geometry/se3.h), each step halved until
// the cost decreases. The prior's Jacobian is differentiated numerically, so
// the fixed point is a stationary point of E itself.
//
// The same form aligns an object motion: with the hybrid motion residual
// X^{-1} H L_e m^L - z = G^{-1} (L_e m^L) - z for G = H^{-1} X, align G to the
// points L_e m^L and take H = X G^{-1}.
//
// Not aligned (the result is X_prior, `reason` says why): fewer than
// min_points points, a degenerate spread (points on a line fix no rotation
// about it), non-finite input, or no decrease of E.
#ifndef DYNOJEPP_ESTIMATION_POSE_ALIGNMENT_H_
#define DYNOJEPP_ESTIMATION_POSE_ALIGNMENT_H_

#include <string>
#include <vector>

#include "Eigen/Core"
#include "dynojepp/geometry/se3.h"

namespace dynojepp {

struct AlignmentPoint {
  Eigen::Vector3d m_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d z_body = Eigen::Vector3d::Zero();
  // Upper-triangular square root of the information of z_body.
  Eigen::Matrix3d sqrt_info = Eigen::Matrix3d::Identity();
};

struct PoseAlignmentOptions {
  int min_points = 6;
  // On whitened point residuals, as the Estimator's point factors.
  double huber_threshold = 2.0;
  int max_iterations = 10;
  // Second largest standard deviation of the m_i about their mean (m).
  double min_spread = 0.05;
  // Stop when the step's max |delta| is below this.
  double step_tolerance = 1e-10;
};

struct PoseAlignment {
  SE3d T_world_body;  // X_prior when !aligned
  bool aligned = false;
  std::string reason;  // why not aligned
  int num_points = 0;
  // Points whose whitened residual is within the Huber threshold at the end.
  int num_inliers = 0;
  int iterations = 0;
  double initial_cost = 0.0;  // E(X_prior)
  double final_cost = 0.0;    // E(T_world_body)
};

// E(X) above.
double AlignmentCost(const std::vector<AlignmentPoint>& points,
                     const SE3d& X,
                     const SE3d& X_prior,
                     const Matrix6d& prior_sqrt_info,
                     double huber_threshold);

PoseAlignment AlignPose(const std::vector<AlignmentPoint>& points,
                        const SE3d& X_prior,
                        const Matrix6d& prior_sqrt_info,
                        const PoseAlignmentOptions& options);

}  // namespace dynojepp

#endif  // DYNOJEPP_ESTIMATION_POSE_ALIGNMENT_H_

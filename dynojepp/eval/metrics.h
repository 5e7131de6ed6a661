// Accuracy metrics of the estimation module (DESIGN.md Sec. 7).
//
// Motion error (DynoSAM's definition): for an object with ground-truth poses
// L_k and estimated frame-to-frame world motions H^_k = ^W_{k-1}H^_k,
//   E_k = L_k^{-1} * H^_k * L_{k-1},
//   ME_t = |t(E_k)| (m),  ME_r = rotation angle of E_k (deg),
// E_k = I exactly when H^_k = L_k L_{k-1}^{-1}; the result does not depend on
// which body-fixed frame the ground-truth poses use. Per object: the RMSE over
// its frames; overall: the mean over objects.
//
// Ego trajectory: ATE = RMSE of |t(X^_k) - t(X_k)| over common frames, no
// alignment (the estimator's world frame is the ground truth's); RPE over one
// frame: E_k = (X_{k-1}^{-1} X_k)^{-1} (X^_{k-1}^{-1} X^_k), RMSE of its
// translation (m) and rotation angle (deg). "k-1" is always the previous
// ground-truth frame.
#ifndef DYNOJEPP_EVAL_METRICS_H_
#define DYNOJEPP_EVAL_METRICS_H_

#include <cstdint>
#include <map>

#include "dynojepp/geometry/se3.h"

namespace dynojepp {

// Rotation angle of T in degrees, in [0, 180].
double RotationAngleDeg(const SE3d& T);

struct MotionError {
  double rmse_t = 0.0;      // m
  double rmse_r_deg = 0.0;  // deg
  int frames = 0;           // frames used (an estimate and both gt poses)
};

// One object: estimated_motions[k] = ^W_{k-1}H^_k; gt_poses[k] = L_k.
MotionError ObjectMotionError(const std::map<int64_t, SE3d>& estimated_motions,
                              const std::map<int64_t, SE3d>& gt_poses);

struct MotionErrorSummary {
  double me_t = 0.0;      // mean over objects of the per-object RMSE, m
  double me_r_deg = 0.0;  // deg
  std::map<int64_t, MotionError> per_object;  // objects with >= 1 frame
};

// Objects present in both maps; objects without any usable frame are left
// out of the mean.
MotionErrorSummary MeanMotionError(
    const std::map<int64_t, std::map<int64_t, SE3d>>& estimated_motions,
    const std::map<int64_t, std::map<int64_t, SE3d>>& gt_poses);

// ATE (m) over the frames present in both; 0 if none.
double AbsoluteTrajectoryError(const std::map<int64_t, SE3d>& estimated,
                               const std::map<int64_t, SE3d>& gt);

struct RelativePoseError {
  double rmse_t = 0.0;
  double rmse_r_deg = 0.0;
  int pairs = 0;
};

RelativePoseError OneFrameRelativePoseError(
    const std::map<int64_t, SE3d>& estimated,
    const std::map<int64_t, SE3d>& gt);

}  // namespace dynojepp

#endif  // DYNOJEPP_EVAL_METRICS_H_

// Object motion prediction (paper Sec. V-C, V-E; DESIGN.md §4).
//
// For one tracked object with two consecutive motion estimates H_{f-1}, H_f
// (^W_e H motions relative to the object's embedded frame L_e, estimation
// blocks of the window, or constant copies once they left it), predicts
// H_{f+1}, ..., H_{k+N}: blocks owned by Module::kPrediction, keyed
// PredictedMotionKey(object, frame). f = k while the object is in view; an
// object that left the field of view at f < k keeps being predicted from its
// last estimate. Factors, all owned by prediction and added through an
// AddFactorFn (so the flow policy makes the ones touching the estimated
// H_{f-1}, H_f directed):
//   object smoothing  (H_{t-2}, H_{t-1}, H_t) for every predicted t: the same
//                     ObjectSmoothingFactor (Eq. 7) and covariance as
//                     estimation; constant body-frame velocity;
//   static obstacle   StaticObstacleMotionFactor on every predicted H_t: the
//                     hinge max(0, d_os - esdf(t(H_t L_e))) on the CoM, with
//                     d_os = object radius + margin, so that predicted
//                     objects slide along walls instead of through them.
// The cooperative (C-DynoJEPP) dynamic obstacle factors are added by the
// joint step (pipeline/dynojepp_system.h), also owned by prediction.
//
// Initial values: the warm start (the previous step's prediction for the same
// frames and the same L_e) where available, else the last frame-to-frame
// motion W = H_f H_{f-1}^{-1} rolled forward, H_{t+1} = W H_t (that is the
// smoothing factors' optimum: L_{t+1} = L_t (L_{t-1}^{-1} L_t)).
#ifndef DYNOJEPP_PREDICTION_OBJECT_PREDICTOR_H_
#define DYNOJEPP_PREDICTION_OBJECT_PREDICTOR_H_

#include <cstdint>
#include <map>
#include <vector>

#include "dynojepp/geometry/se3.h"
#include "dynojepp/graph/module.h"
#include "dynojepp/graph/window.h"
#include "dynojepp/map/esdf.h"

namespace dynojepp {

// A predicted motion H_t of an object (prediction blocks).
inline Key PredictedMotionKey(int64_t object, int64_t frame) {
  return Key{'q', object, frame};
}
// A constant copy of an estimated motion that has left the window.
inline Key AnchorMotionKey(int64_t object, int64_t frame) {
  return Key{'r', object, frame};
}

struct PredictionConfig {
  // Tangent covariance of the change of body-frame velocity per frame (Eq.
  // 7). The joint step copies the estimator's, so that prediction and
  // estimation use the same factor and covariance.
  Matrix6d smoothing_covariance =
      (Vector6d() << 0.01, 0.01, 0.01, 0.001, 0.001, 0.001)
          .finished()
          .asDiagonal();
  // Static obstacle hinge on the predicted CoM: d_os = radius + margin (plus
  // half an ESDF cell, map/esdf.h), weight 30 as planning's.
  double static_margin = 0.05;
  double static_obstacle_weight = 30.0;
  // An object out of view is predicted from its last estimate for this long.
  double max_unseen_seconds = 2.0;
};

// The two last estimated motions of an object (blocks already in the
// window: estimated H_{f-1}, H_f, or constant anchor copies).
struct PredictionAnchor {
  int64_t object = 0;
  SE3d L_e;
  int64_t last_frame = 0;  // f
  double* H_prev = nullptr;  // H_{f-1} [7]
  double* H_last = nullptr;  // H_f [7]
  double radius = 0.3;       // object radius (m)
};

// What AddObjectPrediction added.
struct ObjectPredictionBlocks {
  int64_t object = 0;
  SE3d L_e;
  int64_t first_frame = 0;      // f + 1
  std::vector<double*> motions;  // H_{f+1}, ..., H_{last_frame}
  int num_smoothing = 0;
  int num_static_obstacle = 0;

  // H_t (nullptr if t is not predicted).
  double* Motion(int64_t t) const {
    const int64_t i = t - first_frame;
    return i >= 0 && i < static_cast<int64_t>(motions.size()) ? motions[i]
                                                               : nullptr;
  }
};

// Adds H_{f+1..last_frame} and their factors to `window` (factors through
// `add`). `esdf` may be null (no static obstacle factors); `warm_start` maps
// frames to initial values (used only for predicted frames it holds). Returns
// an empty result (nothing added) if last_frame <= f or a block exists.
ObjectPredictionBlocks AddObjectPrediction(
    const PredictionConfig& config,
    const PredictionAnchor& anchor,
    int64_t last_frame,
    const Esdf* esdf,
    const std::map<int64_t, SE3d>& warm_start,
    Window* window,
    const AddFactorFn& add);

// The constant-velocity roll-out of the initialisation: H_{f+i} = W^i H_f,
// W = H_f H_{f-1}^{-1}, i = 1..n.
std::vector<SE3d> RollOutMotion(const SE3d& H_prev, const SE3d& H_last, int n);

}  // namespace dynojepp

#endif  // DYNOJEPP_PREDICTION_OBJECT_PREDICTOR_H_

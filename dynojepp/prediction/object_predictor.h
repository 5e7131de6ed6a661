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
//   turn end          map-aware turns (prediction/map_aware_roll_out.h):
//                     where the constant-twist roll-out of a turning object
//                     runs into the static map, the smoothing factor of the
//                     frame at which the object's heading first has a free
//                     straight run is a TurnEndSmoothingFactor (the object
//                     stops turning there); in free space nothing changes.
// The cooperative (C-DynoJEPP) dynamic obstacle factors are added by the
// joint step (pipeline/dynojepp_system.h), also owned by prediction.
//
// Initial values: the warm start (the previous step's prediction for the same
// frames and the same L_e) where available, else the last frame-to-frame
// motion W = H_f H_{f-1}^{-1} rolled forward, H_{t+1} = W H_t (that is the
// smoothing factors' optimum: L_{t+1} = L_t (L_{t-1}^{-1} L_t)), or with a
// turn end its map-aware roll-out (PredictionRollOut).
//
// Conservative anchors (issue #6): an object whose motion estimate is not
// trusted yet (a fresh or degenerate track, prediction/track_gate.h) is
// predicted by a constant-velocity translation of its centroid, without
// rotation, and with an inflated radius: MakeConservativeAnchor replaces
// H_{f-1} by a constant prediction-owned block H'_{f-1} = D^{-1} H_f with
// D = (I, d), d = t(L_f) - t(L_{f-1}) (its length capped at
// max_untrusted_step), so that the same smoothing factors roll forward
// W' = H_f H'_{f-1}^{-1} = D: L_{f+i} = (R_f, t(L_f) + i d). The factor on
// H_f itself is unchanged (directed from the estimate as before).
#ifndef DYNOJEPP_PREDICTION_OBJECT_PREDICTOR_H_
#define DYNOJEPP_PREDICTION_OBJECT_PREDICTOR_H_

#include <cmath>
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
// The constant H'_{f-1} of a conservative anchor (see the file comment).
inline Key ConservativeAnchorKey(int64_t object, int64_t frame) {
  return Key{'c', object, frame};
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
  // Conservative anchors (file comment): the centroid step d per frame is
  // capped at this length (m; 0.2 m per 0.1 s frame = 2 m/s, twice the
  // fastest object of the scenarios), and the object radius is inflated by
  // untrusted_radius_inflation (m) in the static and dynamic obstacle
  // factors, for the unmodelled error of a motion from two or three frames.
  double max_untrusted_step = 0.2;
  double untrusted_radius_inflation = 0.15;
  // Map-aware turns (file comment; needs an Esdf). False: the paper's
  // constant-twist smoothing chain everywhere.
  bool map_aware_turns = true;
  // A constant-twist roll-out turning by more than this over the horizon
  // (rad) is treated as implausible too (map_aware_roll_out.h).
  double max_predicted_turn = M_PI;
  // Free straight runs longer than this (m) count as equal when choosing
  // where a turn ends (map_aware_roll_out.h).
  double max_free_run = 10.0;
  // True: predicted motions change only in the plane (x, y, yaw;
  // prediction/planar_motion_manifold.h says why), their z, roll and pitch
  // stay at the roll-out's. Off by default (README "Why the prediction
  // stage stops at its cap"): it removes the tilt but not the
  // non-convergence, and the Table II directed run of exp04_crossing (seed
  // 1) ended in an object collision with it. False: the full SE(3)
  // manifold (the paper's).
  bool planar_motion = false;
};

// The two last estimated motions of an object (blocks already in the
// window: estimated H_{f-1}, H_f, or constant anchor copies).
struct PredictionAnchor {
  int64_t object = 0;
  SE3d L_e;
  int64_t last_frame = 0;    // f
  double* H_prev = nullptr;  // H_{f-1} [7]
  double* H_last = nullptr;  // H_f [7]
  double radius = 0.3;       // object radius (m)
  // Set by MakeConservativeAnchor: H_prev is then the constant H'_{f-1} and
  // H_prev_estimate the estimated H_{f-1} it is made from.
  bool conservative = false;
  double* H_prev_estimate = nullptr;
};

// What AddObjectPrediction added.
struct ObjectPredictionBlocks {
  int64_t object = 0;
  SE3d L_e;
  int64_t first_frame = 0;       // f + 1
  std::vector<double*> motions;  // H_{f+1}, ..., H_{last_frame}
  int num_smoothing = 0;         // including the turn-end factor
  int num_static_obstacle = 0;
  // Index i of motions whose smoothing factor is a TurnEndSmoothingFactor
  // (map_aware_roll_out.h), or -1.
  int turn_end = -1;
  // The smoothing factor of each motion, and the d_os of the clearance
  // check and the static obstacle factors (RefreshPrediction).
  std::vector<ceres::ResidualBlockId> smoothing_factors;
  double d_os = 0.0;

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

// Makes `anchor` conservative (see the file comment): adds the constant
// block ConservativeAnchorKey(object, f) (module prediction) holding
// H'_{f-1} computed from the current values of H_prev and H_last, points
// H_prev at it, keeps the estimated H_{f-1} in H_prev_estimate, and adds
// untrusted_radius_inflation to the radius. False (anchor unchanged) if the
// anchor has no motions or the block exists.
bool MakeConservativeAnchor(const PredictionConfig& config,
                            Window* window,
                            PredictionAnchor* anchor);

// H'_{f-1} = D^{-1} H_f from H_{f-1}, H_f and L_e (the file comment).
SE3d ConservativePreviousMotion(const PredictionConfig& config,
                                const SE3d& L_e,
                                const SE3d& H_prev,
                                const SE3d& H_last);

// Recomputes a conservative anchor's H'_{f-1} from the current values of
// H_prev_estimate and H_last (after an estimation stage has solved them).
// No-op for an anchor that is not conservative.
void RefreshConservativeAnchor(const PredictionConfig& config,
                               const PredictionAnchor& anchor);

// After an estimation stage has solved the anchor's H_{f-1}, H_f (and
// RefreshConservativeAnchor has run): re-decides the map-aware turn end from
// the solved values (the one decided in AddObjectPrediction was made from
// the unsolved ones), swapping the smoothing factors concerned through
// `add`, and re-initialises the predicted motions with PredictionRollOut.
// Without an Esdf or with map_aware_turns off it only re-initialises.
void RefreshPrediction(const PredictionConfig& config,
                       const Esdf* esdf,
                       const PredictionAnchor& anchor,
                       Window* window,
                       const AddFactorFn& add,
                       ObjectPredictionBlocks* blocks);

// The roll-out that is the optimum of `blocks`' smoothing chain (constant
// twist, or turning until blocks.turn_end) from the current values of the
// anchor's H_{f-1}, H_f: initial values after an estimation stage.
std::vector<SE3d> PredictionRollOut(const PredictionAnchor& anchor,
                                    const ObjectPredictionBlocks& blocks);

// The constant-velocity roll-out of the initialisation: H_{f+i} = W^i H_f,
// W = H_f H_{f-1}^{-1}, i = 1..n.
std::vector<SE3d> RollOutMotion(const SE3d& H_prev, const SE3d& H_last, int n);

}  // namespace dynojepp

#endif  // DYNOJEPP_PREDICTION_OBJECT_PREDICTOR_H_

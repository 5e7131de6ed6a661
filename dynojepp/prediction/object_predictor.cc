#include "dynojepp/prediction/object_predictor.h"

#include <algorithm>

#include "dynojepp/factors/object_smoothing_factor.h"
#include "dynojepp/factors/sqrt_information.h"
#include "dynojepp/factors/static_obstacle_factor.h"
#include "dynojepp/geometry/se3_manifold.h"
#include "dynojepp/prediction/map_aware_roll_out.h"
#include "dynojepp/prediction/planar_motion_manifold.h"
#include "dynojepp/prediction/turn_end_smoothing_factor.h"

namespace dynojepp {

namespace {

// The smoothing factor of motion i: (H_{t-2}, H_{t-1}, H_t) with t = f+1+i,
// a TurnEndSmoothingFactor at the turn end (map_aware_roll_out.h).
ceres::ResidualBlockId AddSmoothingFactor(const PredictionAnchor& anchor,
                                          const Matrix6d& sqrt_info,
                                          const ObjectPredictionBlocks& p,
                                          int i,
                                          const AddFactorFn& add) {
  double* H_2 =
      i >= 2 ? p.motions[i - 2] : (i == 1 ? anchor.H_last : anchor.H_prev);
  double* H_1 = i >= 1 ? p.motions[i - 1] : anchor.H_last;
  return add(Module::kPrediction,
             i == p.turn_end
                 ? TurnEndSmoothingFactor::Create(anchor.L_e, sqrt_info)
                 : ObjectSmoothingFactor::Create(anchor.L_e, sqrt_info),
             nullptr,
             {H_2, H_1, p.motions[i]});
}

}  // namespace

std::vector<SE3d> RollOutMotion(const SE3d& H_prev, const SE3d& H_last, int n) {
  const SE3d W = H_last * H_prev.inverse();
  std::vector<SE3d> out;
  out.reserve(n > 0 ? n : 0);
  SE3d H = H_last;
  for (int i = 0; i < n; ++i) {
    H = W * H;
    out.push_back(H);
  }
  return out;
}

void RefreshPrediction(const PredictionConfig& config,
                       const Esdf* esdf,
                       const PredictionAnchor& anchor,
                       Window* window,
                       const AddFactorFn& add,
                       ObjectPredictionBlocks* blocks) {
  const int n = static_cast<int>(blocks->motions.size());
  if (n == 0 || anchor.H_prev == nullptr || anchor.H_last == nullptr) return;
  Matrix6d sqrt_info = Matrix6d::Identity();
  if (esdf != nullptr && config.map_aware_turns &&
      blocks->smoothing_factors.size() == blocks->motions.size() &&
      SqrtInformation<6>(config.smoothing_covariance, &sqrt_info)) {
    const int turn_end =
        RollOutMotionRespectingMap(*esdf,
                                   anchor.L_e,
                                   SE3d::FromArray(anchor.H_prev),
                                   SE3d::FromArray(anchor.H_last),
                                   n,
                                   blocks->d_os,
                                   config.max_predicted_turn,
                                   config.max_free_run)
            .turn_end;
    if (turn_end != blocks->turn_end) {
      const int old_end = blocks->turn_end;
      blocks->turn_end = turn_end;
      for (int i : {old_end, turn_end}) {
        if (i < 0) continue;
        window->RemoveFactor(blocks->smoothing_factors[i]);
        blocks->smoothing_factors[i] =
            AddSmoothingFactor(anchor, sqrt_info, *blocks, i, add);
      }
    }
  }
  const std::vector<SE3d> roll = PredictionRollOut(anchor, *blocks);
  for (int i = 0; i < n; ++i) roll[i].ToArray(blocks->motions[i]);
}

std::vector<SE3d> PredictionRollOut(const PredictionAnchor& anchor,
                                    const ObjectPredictionBlocks& blocks) {
  return RollOutMotionWithTurnEnd(anchor.L_e,
                                  SE3d::FromArray(anchor.H_prev),
                                  SE3d::FromArray(anchor.H_last),
                                  static_cast<int>(blocks.motions.size()),
                                  blocks.turn_end);
}

SE3d ConservativePreviousMotion(const PredictionConfig& config,
                                const SE3d& L_e,
                                const SE3d& H_prev,
                                const SE3d& H_last) {
  Eigen::Vector3d d =
      (H_last * L_e).translation() - (H_prev * L_e).translation();
  const double cap = std::max(0.0, config.max_untrusted_step);
  if (!d.allFinite()) d.setZero();
  if (d.norm() > cap) d *= cap / d.norm();
  const SE3d D(Eigen::Quaterniond::Identity(), d);
  return D.inverse() * H_last;
}

bool MakeConservativeAnchor(const PredictionConfig& config,
                            Window* window,
                            PredictionAnchor* anchor) {
  if (anchor->H_prev == nullptr || anchor->H_last == nullptr ||
      anchor->conservative) {
    return false;
  }
  const Key key = ConservativeAnchorKey(anchor->object, anchor->last_frame);
  if (window->Has(key)) return false;
  double buffer[kPoseSize];
  ConservativePreviousMotion(config,
                             anchor->L_e,
                             SE3d::FromArray(anchor->H_prev),
                             SE3d::FromArray(anchor->H_last))
      .ToArray(buffer);
  double* block = window->AddBlock(key,
                                   Module::kPrediction,
                                   anchor->last_frame - 1,
                                   kPoseSize,
                                   buffer,
                                   SharedSE3Manifold());
  if (block == nullptr) return false;
  window->SetConstant(key);
  anchor->H_prev_estimate = anchor->H_prev;
  anchor->H_prev = block;
  anchor->conservative = true;
  anchor->radius += std::max(0.0, config.untrusted_radius_inflation);
  return true;
}

void RefreshConservativeAnchor(const PredictionConfig& config,
                               const PredictionAnchor& anchor) {
  if (!anchor.conservative || anchor.H_prev_estimate == nullptr ||
      anchor.H_prev == nullptr || anchor.H_last == nullptr) {
    return;
  }
  ConservativePreviousMotion(config,
                             anchor.L_e,
                             SE3d::FromArray(anchor.H_prev_estimate),
                             SE3d::FromArray(anchor.H_last))
      .ToArray(anchor.H_prev);
}

ObjectPredictionBlocks AddObjectPrediction(
    const PredictionConfig& config,
    const PredictionAnchor& anchor,
    int64_t last_frame,
    const Esdf* esdf,
    const std::map<int64_t, SE3d>& warm_start,
    Window* window,
    const AddFactorFn& add) {
  ObjectPredictionBlocks out;
  out.object = anchor.object;
  out.L_e = anchor.L_e;
  out.first_frame = anchor.last_frame + 1;
  const int n = static_cast<int>(last_frame - anchor.last_frame);
  if (n <= 0 || anchor.H_prev == nullptr || anchor.H_last == nullptr) {
    return out;
  }
  for (int i = 0; i < n; ++i) {
    if (window->Has(PredictedMotionKey(anchor.object, out.first_frame + i))) {
      return out;
    }
  }
  Matrix6d sqrt_info = Matrix6d::Identity();
  if (!SqrtInformation<6>(config.smoothing_covariance, &sqrt_info)) {
    return out;  // not a covariance: nothing added
  }
  const double d_os = anchor.radius + config.static_margin +
                      (esdf != nullptr ? 0.5 * esdf->resolution() : 0.0);
  const SE3d H_prev = SE3d::FromArray(anchor.H_prev);
  const SE3d H_last = SE3d::FromArray(anchor.H_last);
  std::vector<SE3d> roll;
  if (esdf != nullptr && config.map_aware_turns) {
    MapAwareRollOut map_aware =
        RollOutMotionRespectingMap(*esdf,
                                   anchor.L_e,
                                   H_prev,
                                   H_last,
                                   n,
                                   d_os,
                                   config.max_predicted_turn,
                                   config.max_free_run);
    roll = std::move(map_aware.motions);
    out.turn_end = map_aware.turn_end;
  } else {
    roll = RollOutMotion(H_prev, H_last, n);
  }
  double buffer[kPoseSize];
  for (int i = 0; i < n; ++i) {
    const int64_t t = out.first_frame + i;
    auto it = warm_start.find(t);
    const SE3d& init = it != warm_start.end() ? it->second : roll[i];
    init.ToArray(buffer);
    out.motions.push_back(window->AddBlock(
        PredictedMotionKey(anchor.object, t),
        Module::kPrediction,
        t,
        kPoseSize,
        buffer,
        config.planar_motion
            ? static_cast<ceres::Manifold*>(SharedPlanarMotionManifold())
            : SharedSE3Manifold()));
  }
  out.d_os = d_os;
  for (int i = 0; i < n; ++i) {
    out.smoothing_factors.push_back(
        AddSmoothingFactor(anchor, sqrt_info, out, i, add));
    ++out.num_smoothing;
    if (esdf != nullptr) {
      add(Module::kPrediction,
          StaticObstacleMotionFactor::Create(
              esdf, anchor.L_e, d_os, config.static_obstacle_weight),
          nullptr,
          {out.motions[i]});
      ++out.num_static_obstacle;
    }
  }
  return out;
}

}  // namespace dynojepp

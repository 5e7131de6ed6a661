#include "dynojepp/prediction/object_predictor.h"

#include <algorithm>

#include "dynojepp/factors/object_smoothing_factor.h"
#include "dynojepp/factors/sqrt_information.h"
#include "dynojepp/factors/static_obstacle_factor.h"
#include "dynojepp/geometry/se3_manifold.h"

namespace dynojepp {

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
  const std::vector<SE3d> roll = RollOutMotion(
      SE3d::FromArray(anchor.H_prev), SE3d::FromArray(anchor.H_last), n);
  Matrix6d sqrt_info = Matrix6d::Identity();
  if (!SqrtInformation<6>(config.smoothing_covariance, &sqrt_info)) {
    return out;  // not a covariance: nothing added
  }
  const double d_os = anchor.radius + config.static_margin +
                      (esdf != nullptr ? 0.5 * esdf->resolution() : 0.0);
  double buffer[kPoseSize];
  for (int i = 0; i < n; ++i) {
    const int64_t t = out.first_frame + i;
    auto it = warm_start.find(t);
    const SE3d& init = it != warm_start.end() ? it->second : roll[i];
    init.ToArray(buffer);
    out.motions.push_back(window->AddBlock(PredictedMotionKey(anchor.object, t),
                                           Module::kPrediction,
                                           t,
                                           kPoseSize,
                                           buffer,
                                           SharedSE3Manifold()));
  }
  for (int i = 0; i < n; ++i) {
    double* H_2 =
        i >= 2 ? out.motions[i - 2] : (i == 1 ? anchor.H_last : anchor.H_prev);
    double* H_1 = i >= 1 ? out.motions[i - 1] : anchor.H_last;
    add(Module::kPrediction,
        ObjectSmoothingFactor::Create(anchor.L_e, sqrt_info),
        nullptr,
        {H_2, H_1, out.motions[i]});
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

#include "dynojepp/eval/metrics.h"

#include <cmath>
#include <iterator>

namespace dynojepp {

double RotationAngleDeg(const SE3d& T) {
  const Eigen::Quaterniond& q = T.rotation();
  const double angle =
      2.0 * std::atan2(q.vec().norm(), std::abs(q.w()));  // short way round
  return angle * 180.0 / M_PI;
}

MotionError ObjectMotionError(const std::map<int64_t, SE3d>& estimated_motions,
                              const std::map<int64_t, SE3d>& gt_poses) {
  MotionError e;
  double sum_t = 0.0, sum_r = 0.0;
  for (const auto& [k, H] : estimated_motions) {
    auto it = gt_poses.find(k);
    if (it == gt_poses.end() || it == gt_poses.begin()) continue;
    const SE3d& L_k = it->second;
    const SE3d& L_prev = std::prev(it)->second;
    const SE3d E = L_k.inverse() * H * L_prev;
    sum_t += E.translation().squaredNorm();
    const double r = RotationAngleDeg(E);
    sum_r += r * r;
    ++e.frames;
  }
  if (e.frames > 0) {
    e.rmse_t = std::sqrt(sum_t / e.frames);
    e.rmse_r_deg = std::sqrt(sum_r / e.frames);
  }
  return e;
}

MotionErrorSummary MeanMotionError(
    const std::map<int64_t, std::map<int64_t, SE3d>>& estimated_motions,
    const std::map<int64_t, std::map<int64_t, SE3d>>& gt_poses) {
  MotionErrorSummary s;
  for (const auto& [object, motions] : estimated_motions) {
    auto gt = gt_poses.find(object);
    if (gt == gt_poses.end()) continue;
    const MotionError e = ObjectMotionError(motions, gt->second);
    if (e.frames == 0) continue;
    s.per_object[object] = e;
    s.me_t += e.rmse_t;
    s.me_r_deg += e.rmse_r_deg;
  }
  if (!s.per_object.empty()) {
    s.me_t /= s.per_object.size();
    s.me_r_deg /= s.per_object.size();
  }
  return s;
}

double AbsoluteTrajectoryError(const std::map<int64_t, SE3d>& estimated,
                               const std::map<int64_t, SE3d>& gt) {
  double sum = 0.0;
  int n = 0;
  for (const auto& [k, X] : estimated) {
    auto it = gt.find(k);
    if (it == gt.end()) continue;
    sum += (X.translation() - it->second.translation()).squaredNorm();
    ++n;
  }
  return n > 0 ? std::sqrt(sum / n) : 0.0;
}

RelativePoseError OneFrameRelativePoseError(
    const std::map<int64_t, SE3d>& estimated,
    const std::map<int64_t, SE3d>& gt) {
  RelativePoseError e;
  double sum_t = 0.0, sum_r = 0.0;
  for (auto it = gt.begin(); it != gt.end(); ++it) {
    if (it == gt.begin()) continue;
    const auto prev = std::prev(it);
    auto a = estimated.find(prev->first);
    auto b = estimated.find(it->first);
    if (a == estimated.end() || b == estimated.end()) continue;
    const SE3d d_gt = prev->second.inverse() * it->second;
    const SE3d d_est = a->second.inverse() * b->second;
    const SE3d E = d_gt.inverse() * d_est;
    sum_t += E.translation().squaredNorm();
    const double r = RotationAngleDeg(E);
    sum_r += r * r;
    ++e.pairs;
  }
  if (e.pairs > 0) {
    e.rmse_t = std::sqrt(sum_t / e.pairs);
    e.rmse_r_deg = std::sqrt(sum_r / e.pairs);
  }
  return e;
}

}  // namespace dynojepp

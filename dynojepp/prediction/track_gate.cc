#include "dynojepp/prediction/track_gate.h"

#include <algorithm>
#include <cmath>

#include "Eigen/Eigenvalues"

namespace dynojepp {

ObjectObservationQuality AssessObservation(
    const std::vector<Eigen::Vector3d>& points) {
  ObjectObservationQuality q;
  q.num_points = static_cast<int>(points.size());
  if (points.size() < 2) return q;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : points) {
    cov += (p - mean) * (p - mean).transpose();
  }
  cov /= static_cast<double>(points.size());
  if (!cov.allFinite()) return q;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(
      cov, Eigen::EigenvaluesOnly);
  // Ascending eigenvalues; report descending standard deviations.
  for (int i = 0; i < 3; ++i) {
    q.spread[i] = std::sqrt(std::max(0.0, eig.eigenvalues()[2 - i]));
  }
  return q;
}

bool WellObserved(const TrackGateConfig& config,
                  const ObjectObservationQuality& q) {
  return q.num_points >= config.min_trusted_points &&
         q.spread[1] >= config.min_point_spread;
}

void TrackGate::Observe(const FrameInput& frame) {
  std::map<int64_t, std::vector<Eigen::Vector3d>> points;
  for (const PointObservation& p : frame.points) {
    if (p.object_id == kStaticObject) continue;
    if (!p.p_camera.allFinite()) continue;
    points[p.object_id].push_back(p.p_camera);
  }
  for (const auto& [object, cloud] : points) {
    const bool good = WellObserved(config_, AssessObservation(cloud));
    auto it = objects_.find(object);
    const bool continues = it != objects_.end() && has_frame_ &&
                           it->second.last_frame == last_frame_fed_;
    State& s = objects_[object];
    if (!continues) s.good_frames = 0;
    if (good) ++s.good_frames;
    s.last_good = good;
    s.last_frame = frame.frame;
  }
  has_frame_ = true;
  last_frame_fed_ = frame.frame;
}

bool TrackGate::Trusted(int64_t object, int64_t f) const {
  auto it = objects_.find(object);
  return it != objects_.end() && it->second.last_frame == f &&
         it->second.good_frames >= config_.min_trusted_frames;
}

int TrackGate::WellObservedFrames(int64_t object) const {
  auto it = objects_.find(object);
  return it == objects_.end() ? 0 : it->second.good_frames;
}

bool TrackGate::LastFrameWellObserved(int64_t object) const {
  auto it = objects_.find(object);
  return it != objects_.end() && it->second.last_good;
}

int64_t TrackGate::LastObservedFrame(int64_t object) const {
  auto it = objects_.find(object);
  return it == objects_.end() ? -1 : it->second.last_frame;
}

}  // namespace dynojepp

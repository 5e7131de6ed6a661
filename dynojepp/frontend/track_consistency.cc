#include "dynojepp/frontend/track_consistency.h"

#include <algorithm>
#include <cmath>

namespace dynojepp {

void TrackConsistency::AddFrame(const FrontendObservations& observations,
                                const SE3d& T_world_camera,
                                const std::map<int, SE3d>& T_world_object) {
  for (const FrontendObservation& o : observations) {
    Eigen::Vector3d m = T_world_camera * o.p_camera;
    if (o.object_id != kStaticObjectId) {
      const auto it = T_world_object.find(o.object_id);
      if (it == T_world_object.end()) continue;
      m = it->second.inverse() * m;
    }
    auto [it, inserted] =
        first_.try_emplace(o.track_id, First{o.object_id, m, 0});
    ++it->second.seen;
    if (inserted) continue;
    const double error = (m - it->second.m).norm();
    (o.object_id == kStaticObjectId ? static_errors_ : object_errors_)
        .push_back(error);
  }
}

ConsistencyStats TrackConsistency::Summarise(
    const std::vector<double>& errors) const {
  ConsistencyStats s;
  s.observations = static_cast<int>(errors.size());
  if (errors.empty()) return s;
  std::vector<double> sorted = errors;
  std::sort(sorted.begin(), sorted.end());
  auto quantile = [&](double q) {
    const size_t i = static_cast<size_t>(q * (sorted.size() - 1) + 0.5);
    return sorted[std::min(i, sorted.size() - 1)];
  };
  s.median_m = quantile(0.5);
  s.p95_m = quantile(0.95);
  s.max_m = sorted.back();
  double sum_sq = 0.0;
  for (double e : sorted) sum_sq += e * e;
  s.rms_m = std::sqrt(sum_sq / sorted.size());
  const bool want_static = &errors == &static_errors_;
  for (const auto& [id, first] : first_) {
    if (first.seen >= 2 &&
        (first.object_id == kStaticObjectId) == want_static) {
      ++s.tracks;
    }
  }
  return s;
}

}  // namespace dynojepp

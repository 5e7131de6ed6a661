// Ground-truth check of a feature tracker: a correctly tracked, correctly
// back-projected and correctly associated point is one physical point, so
// its position mapped into the frame it is rigidly attached to (the world
// for static points, the object frame for object points) must not change
// over the frames of its track:
//   static:  m_world  = T_world_camera_k * z_k
//   object:  m_object = T_world_object_k^{-1} * T_world_camera_k * z_k
// The error of an observation is |m_k - m_first| over its track.
#ifndef DYNOJEPP_FRONTEND_TRACK_CONSISTENCY_H_
#define DYNOJEPP_FRONTEND_TRACK_CONSISTENCY_H_

#include <cstdint>
#include <map>
#include <unordered_map>
#include <vector>

#include "dynojepp/frontend/observation.h"
#include "dynojepp/geometry/se3.h"

namespace dynojepp {

struct ConsistencyStats {
  int tracks = 0;        // tracks seen at least twice
  int observations = 0;  // observations after the first of their track
  double median_m = 0.0;
  double p95_m = 0.0;
  double max_m = 0.0;
  double rms_m = 0.0;
};

class TrackConsistency {
 public:
  // T_world_object holds the ground-truth pose of every object visible in
  // this frame; observations of objects without a pose are skipped.
  void AddFrame(const FrontendObservations& observations,
                const SE3d& T_world_camera,
                const std::map<int, SE3d>& T_world_object);

  ConsistencyStats StaticStats() const { return Summarise(static_errors_); }
  ConsistencyStats ObjectStats() const { return Summarise(object_errors_); }
  // Error of every observation after the first of its track, in order.
  const std::vector<double>& static_errors() const { return static_errors_; }
  const std::vector<double>& object_errors() const { return object_errors_; }

 private:
  ConsistencyStats Summarise(const std::vector<double>& errors) const;

  struct First {
    int object_id;
    Eigen::Vector3d m;
    int seen;
  };
  std::unordered_map<std::int64_t, First> first_;
  std::vector<double> static_errors_;
  std::vector<double> object_errors_;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_FRONTEND_TRACK_CONSISTENCY_H_

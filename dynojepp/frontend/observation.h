// The output of the image frontend: one 3D point measurement per live feature
// track and frame. The estimator turns these into its own measurement type
// (static point factor for object_id == 0, hybrid motion factor otherwise).
#ifndef DYNOJEPP_FRONTEND_OBSERVATION_H_
#define DYNOJEPP_FRONTEND_OBSERVATION_H_

#include <cstdint>
#include <vector>

#include "Eigen/Core"

namespace dynojepp {

// Object id of the static background (instance-mask value 0).
constexpr int kStaticObjectId = 0;

struct FrontendObservation {
  // Persistent over frames for as long as the feature is tracked; never
  // reused within one RgbdFrontend.
  std::int64_t track_id = -1;
  // Instance-mask label of the track; kStaticObjectId for the background.
  int object_id = kStaticObjectId;
  // The back-projected point in the camera optical frame (z forward, x right,
  // y down), metres.
  Eigen::Vector3d p_camera = Eigen::Vector3d::Zero();
  // Sub-pixel image position (OpenCV convention: integer coordinates are
  // pixel centres).
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  // Frames this track has been tracked for before this one (0 = detected in
  // this frame).
  int age = 0;
};

using FrontendObservations = std::vector<FrontendObservation>;

}  // namespace dynojepp

#endif  // DYNOJEPP_FRONTEND_OBSERVATION_H_

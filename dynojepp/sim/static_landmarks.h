// Static structure as the camera sees it: fixed 3D landmarks on the faces of
// walls, shelves and boxes, each with a persistent track id.
//
// Every edge between an occupied cell and a free in-map cell is a piece of a
// vertical face. Landmarks are placed along those faces every `spacing`
// metres (measured along each maximal straight face run, the first at half a
// spacing from its end) at each of the given heights, exactly on the face, so
// that they are visible from the free side and hidden from behind.
#ifndef DYNOJEPP_SIM_STATIC_LANDMARKS_H_
#define DYNOJEPP_SIM_STATIC_LANDMARKS_H_

#include <vector>

#include "Eigen/Core"
#include "dynojepp/map/occupancy_grid.h"

namespace dynojepp {
namespace sim {

struct StaticLandmark {
  int track_id = 0;
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  // Unit outward normal of the face (towards free space), z = 0.
  Eigen::Vector3d normal_world = Eigen::Vector3d::Zero();
};

struct StaticLandmarkOptions {
  double spacing = 0.5;                                // m along a face
  std::vector<double> heights = {0.3, 0.8, 1.3, 1.8};  // m above the floor
  int first_track_id = 0;
};

// Deterministic: depends only on the grid and the options. Track ids are
// consecutive from first_track_id.
std::vector<StaticLandmark> GenerateStaticLandmarks(
    const OccupancyGrid& grid, const StaticLandmarkOptions& options);

}  // namespace sim
}  // namespace dynojepp

#endif  // DYNOJEPP_SIM_STATIC_LANDMARKS_H_

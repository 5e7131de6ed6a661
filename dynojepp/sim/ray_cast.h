// Line-of-sight tests in the plane: segments against the occupancy grid
// (walls and shelves are taken as infinitely tall) and against vertical
// cylinders (objects).
#ifndef DYNOJEPP_SIM_RAY_CAST_H_
#define DYNOJEPP_SIM_RAY_CAST_H_

#include "Eigen/Core"
#include "dynojepp/map/occupancy_grid.h"

namespace dynojepp {
namespace sim {

// True if the segment from a to b, shortened by end_margin metres at b,
// passes through the interior of an occupied or out-of-map cell. Cells are
// visited in order along the segment (Amanatides & Woo, "A fast voxel
// traversal algorithm", 1987); a segment crossing exactly through a grid
// corner steps diagonally and does not touch the two side cells. A point on
// the face of an occupied cell is visible from the free side with a small
// end_margin (the sensor uses 1e-6 m).
bool SegmentBlockedByMap(const OccupancyGrid& grid,
                         const Eigen::Vector2d& a,
                         const Eigen::Vector2d& b,
                         double end_margin);

// The parameter interval [t_in, t_out] (t in [0, 1] along a -> b) in which
// the segment lies inside the open disc (centre, radius); false if it misses
// the disc. Values are clipped to [0, 1].
bool SegmentDiscInterval(const Eigen::Vector2d& a,
                         const Eigen::Vector2d& b,
                         const Eigen::Vector2d& centre,
                         double radius,
                         double* t_in,
                         double* t_out);

// True if the 3D segment a -> b (shortened by end_margin metres at b) passes
// through the vertical cylinder with axis at `centre`, the given radius and
// z in [z_min, z_max].
bool SegmentHitsCylinder(const Eigen::Vector3d& a,
                         const Eigen::Vector3d& b,
                         const Eigen::Vector2d& centre,
                         double radius,
                         double z_min,
                         double z_max,
                         double end_margin);

}  // namespace sim
}  // namespace dynojepp

#endif  // DYNOJEPP_SIM_RAY_CAST_H_

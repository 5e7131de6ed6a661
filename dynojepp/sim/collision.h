// Exact collision tests of circular footprints against an occupancy grid and
// against each other. A cell is the closed square it covers in the world; a
// disc collides with an occupied cell when the distance from its centre to
// the square is smaller than its radius (touching is not a collision).
// Cells outside the map count as occupied (DESIGN §5).
#ifndef DYNOJEPP_SIM_COLLISION_H_
#define DYNOJEPP_SIM_COLLISION_H_

#include "dynojepp/map/occupancy_grid.h"

namespace dynojepp {
namespace sim {

// Euclidean distance from (x, y) to the square of cell (row, col); 0 inside.
double DistanceToCell(
    const OccupancyGrid& grid, int row, int col, double x, double y);

// True if the disc of `radius` centred at (x, y) overlaps an occupied or
// out-of-map cell. Unknown cells are treated as free (they are drawn by the
// map author; the planner may choose to treat them otherwise).
bool DiscHitsOccupied(const OccupancyGrid& grid,
                      double x,
                      double y,
                      double radius);

// True if two discs overlap (centre distance < sum of radii).
bool DiscsOverlap(double ax,
                  double ay,
                  double a_radius,
                  double bx,
                  double by,
                  double b_radius);

// Distance from (x, y) to the nearest occupied or out-of-map cell, searched
// within max_distance (returns max_distance when none is closer); 0 when the
// point is inside an occupied cell. If nearest_x/y are given they receive the
// closest point of that cell (unchanged when none is found).
double DistanceToOccupied(const OccupancyGrid& grid,
                          double x,
                          double y,
                          double max_distance,
                          double* nearest_x = nullptr,
                          double* nearest_y = nullptr);

}  // namespace sim
}  // namespace dynojepp

#endif  // DYNOJEPP_SIM_COLLISION_H_

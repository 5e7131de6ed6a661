#include "dynojepp/sim/collision.h"

#include <algorithm>
#include <cmath>

namespace dynojepp {
namespace sim {
namespace {

// Closest point of the square [x0, x1] x [y0, y1] to (x, y).
void ClosestPointOfCell(const OccupancyGrid& grid,
                        int row,
                        int col,
                        double x,
                        double y,
                        double* cx,
                        double* cy) {
  const double x0 = grid.origin_x + col * grid.resolution;
  const double y0 = grid.origin_y + row * grid.resolution;
  *cx = std::clamp(x, x0, x0 + grid.resolution);
  *cy = std::clamp(y, y0, y0 + grid.resolution);
}

}  // namespace

double DistanceToCell(
    const OccupancyGrid& grid, int row, int col, double x, double y) {
  double cx = 0.0;
  double cy = 0.0;
  ClosestPointOfCell(grid, row, col, x, y, &cx, &cy);
  return std::hypot(x - cx, y - cy);
}

bool DiscHitsOccupied(const OccupancyGrid& grid,
                      double x,
                      double y,
                      double radius) {
  // A centre outside the map (however far, or NaN) lies in an out-of-map
  // cell at distance 0. (Checked first: the saturated cell indices of a far
  // centre are not its own cell.)
  if (std::isnan(radius)) return true;
  if (radius > 0.0 && !grid.InBounds(grid.CellRow(y), grid.CellCol(x))) {
    return true;
  }
  const int col0 = grid.CellCol(x - radius);
  const int col1 = grid.CellCol(x + radius);
  const int row0 = grid.CellRow(y - radius);
  const int row1 = grid.CellRow(y + radius);
  for (int row = row0; row <= row1; ++row) {
    for (int col = col0; col <= col1; ++col) {
      if (grid.IsOccupied(row, col) &&
          DistanceToCell(grid, row, col, x, y) < radius) {
        return true;
      }
    }
  }
  return false;
}

bool DiscsOverlap(double ax,
                  double ay,
                  double a_radius,
                  double bx,
                  double by,
                  double b_radius) {
  return std::hypot(ax - bx, ay - by) < a_radius + b_radius;
}

double DistanceToOccupied(const OccupancyGrid& grid,
                          double x,
                          double y,
                          double max_distance,
                          double* nearest_x,
                          double* nearest_y) {
  const int col0 = grid.CellCol(x - max_distance);
  const int col1 = grid.CellCol(x + max_distance);
  const int row0 = grid.CellRow(y - max_distance);
  const int row1 = grid.CellRow(y + max_distance);
  double best = max_distance;
  for (int row = row0; row <= row1; ++row) {
    for (int col = col0; col <= col1; ++col) {
      if (!grid.IsOccupied(row, col)) continue;
      double cx = 0.0;
      double cy = 0.0;
      ClosestPointOfCell(grid, row, col, x, y, &cx, &cy);
      const double d = std::hypot(x - cx, y - cy);
      if (d < best) {
        best = d;
        if (nearest_x != nullptr) *nearest_x = cx;
        if (nearest_y != nullptr) *nearest_y = cy;
      }
    }
  }
  return best;
}

}  // namespace sim
}  // namespace dynojepp

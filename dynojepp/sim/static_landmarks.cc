#include "dynojepp/sim/static_landmarks.h"

#include <cmath>

namespace dynojepp {
namespace sim {
namespace {

bool IsFree(const OccupancyGrid& grid, int row, int col) {
  return grid.InBounds(row, col) && grid.At(row, col) == CellState::kFree;
}

bool IsSolid(const OccupancyGrid& grid, int row, int col) {
  return grid.InBounds(row, col) && grid.At(row, col) == CellState::kOccupied;
}

// Emits landmarks along a straight face run of `cells` cells starting at
// world point `start` in direction `along`, facing `normal`.
void EmitRun(const Eigen::Vector2d& start,
             const Eigen::Vector2d& along,
             const Eigen::Vector2d& normal,
             double run_length,
             const StaticLandmarkOptions& options,
             std::vector<StaticLandmark>* out) {
  const int count =
      std::max(1, static_cast<int>(std::floor(run_length / options.spacing)));
  const double step = run_length / count;
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector2d p = start + along * ((i + 0.5) * step);
    for (double h : options.heights) {
      StaticLandmark lm;
      lm.track_id = options.first_track_id + static_cast<int>(out->size());
      lm.p_world = Eigen::Vector3d(p.x(), p.y(), h);
      lm.normal_world = Eigen::Vector3d(normal.x(), normal.y(), 0.0);
      out->push_back(lm);
    }
  }
}

}  // namespace

std::vector<StaticLandmark> GenerateStaticLandmarks(
    const OccupancyGrid& grid, const StaticLandmarkOptions& options) {
  std::vector<StaticLandmark> out;
  const double res = grid.resolution;
  // Horizontal faces (between rows): a face on the top side of an occupied
  // cell (free above) faces +y, on the bottom side faces -y. Scan each row
  // boundary for maximal runs.
  for (int dir = 0; dir < 2; ++dir) {
    const int drow = dir == 0 ? 1 : -1;
    for (int row = 0; row < grid.height; ++row) {
      int col = 0;
      while (col < grid.width) {
        auto is_face = [&](int c) {
          return IsSolid(grid, row, c) && IsFree(grid, row + drow, c);
        };
        if (!is_face(col)) {
          ++col;
          continue;
        }
        const int begin = col;
        while (col < grid.width && is_face(col)) ++col;
        const double y = grid.origin_y + (row + (drow > 0 ? 1 : 0)) * res;
        EmitRun(Eigen::Vector2d(grid.origin_x + begin * res, y),
                Eigen::Vector2d(1.0, 0.0),
                Eigen::Vector2d(0.0, drow),
                (col - begin) * res,
                options,
                &out);
      }
    }
  }
  // Vertical faces (between columns).
  for (int dir = 0; dir < 2; ++dir) {
    const int dcol = dir == 0 ? 1 : -1;
    for (int col = 0; col < grid.width; ++col) {
      int row = 0;
      while (row < grid.height) {
        auto is_face = [&](int r) {
          return IsSolid(grid, r, col) && IsFree(grid, r, col + dcol);
        };
        if (!is_face(row)) {
          ++row;
          continue;
        }
        const int begin = row;
        while (row < grid.height && is_face(row)) ++row;
        const double x = grid.origin_x + (col + (dcol > 0 ? 1 : 0)) * res;
        EmitRun(Eigen::Vector2d(x, grid.origin_y + begin * res),
                Eigen::Vector2d(0.0, 1.0),
                Eigen::Vector2d(dcol, 0.0),
                (row - begin) * res,
                options,
                &out);
      }
    }
  }
  return out;
}

}  // namespace sim
}  // namespace dynojepp

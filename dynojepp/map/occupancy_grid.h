// A 2D occupancy grid in the ROS map_server convention: cell (row 0, col 0)
// is the *bottom-left* cell of the map, i.e. the cell whose lower-left corner
// is the origin; rows grow with world y, columns with world x. (map_server
// images store the top row first: loaders flip them.)
#ifndef DYNOJEPP_MAP_OCCUPANCY_GRID_H_
#define DYNOJEPP_MAP_OCCUPANCY_GRID_H_

#include <cmath>
#include <cstdint>
#include <vector>

namespace dynojepp {

enum class CellState : std::uint8_t { kFree = 0, kOccupied = 1, kUnknown = 2 };

struct OccupancyGrid {
  int width = 0;            // columns (x)
  int height = 0;           // rows (y)
  double resolution = 0.05; // metres per cell
  double origin_x = 0.0;    // world position of the lower-left corner of cell (0, 0)
  double origin_y = 0.0;
  double origin_yaw = 0.0;  // map_server's origin yaw; must be 0 for now
  std::vector<CellState> cells;  // row-major, size width * height

  bool InBounds(int row, int col) const {
    return row >= 0 && row < height && col >= 0 && col < width;
  }
  CellState At(int row, int col) const { return cells[row * width + col]; }
  CellState& At(int row, int col) { return cells[row * width + col]; }
  // Outside the map counts as occupied (paper Sec. V-E, DESIGN §5).
  bool IsOccupied(int row, int col) const {
    return !InBounds(row, col) || At(row, col) == CellState::kOccupied;
  }
  // Continuous cell coordinates of a world point (cell centres at .5).
  double ColOf(double x) const { return (x - origin_x) / resolution; }
  double RowOf(double y) const { return (y - origin_y) / resolution; }
  // Saturating: a point far outside the map (|cell| > 1e9) or NaN maps to a
  // cell far outside the grid instead of an undefined double -> int cast.
  static int CellIndex(double c) {
    if (!(c > -1e9)) return -1000000000;  // also NaN
    if (c > 1e9) return 1000000000;
    return static_cast<int>(std::floor(c));
  }
  int CellCol(double x) const { return CellIndex(ColOf(x)); }
  int CellRow(double y) const { return CellIndex(RowOf(y)); }
  double CellCenterX(int col) const { return origin_x + (col + 0.5) * resolution; }
  double CellCenterY(int row) const { return origin_y + (row + 0.5) * resolution; }
  bool IsOccupiedAt(double x, double y) const {
    return IsOccupied(CellRow(y), CellCol(x));
  }
};

}  // namespace dynojepp

#endif  // DYNOJEPP_MAP_OCCUPANCY_GRID_H_

// Small occupancy grids for the simulator tests.
#ifndef DYNOJEPP_TEST_SIM_TEST_GRIDS_H_
#define DYNOJEPP_TEST_SIM_TEST_GRIDS_H_

#include <random>
#include <string>

#include "dynojepp/map/occupancy_grid.h"

namespace dynojepp {
namespace sim {
namespace testing {

inline OccupancyGrid EmptyGrid(int width,
                               int height,
                               double resolution,
                               double origin_x = 0.0,
                               double origin_y = 0.0) {
  OccupancyGrid g;
  g.width = width;
  g.height = height;
  g.resolution = resolution;
  g.origin_x = origin_x;
  g.origin_y = origin_y;
  g.cells.assign(static_cast<size_t>(width) * height, CellState::kFree);
  return g;
}

// Marks the cells whose centres lie in [x0, x1] x [y0, y1] occupied.
inline void FillRect(
    OccupancyGrid* g, double x0, double x1, double y0, double y1) {
  for (int r = 0; r < g->height; ++r) {
    for (int c = 0; c < g->width; ++c) {
      const double x = g->CellCenterX(c);
      const double y = g->CellCenterY(r);
      if (x >= x0 && x <= x1 && y >= y0 && y <= y1) {
        g->At(r, c) = CellState::kOccupied;
      }
    }
  }
}

// A grid with a random fraction of occupied cells.
inline OccupancyGrid RandomGrid(int width,
                                int height,
                                double resolution,
                                double fill,
                                unsigned seed,
                                double origin_x = 0.0,
                                double origin_y = 0.0) {
  OccupancyGrid g = EmptyGrid(width, height, resolution, origin_x, origin_y);
  std::mt19937 rng(seed);
  std::bernoulli_distribution occupied(fill);
  for (auto& cell : g.cells) {
    if (occupied(rng)) cell = CellState::kOccupied;
  }
  return g;
}

inline std::string WarehouseYaml() {
  return std::string(DYNOJEPP_SOURCE_DIR) + "/data/maps/warehouse.yaml";
}

inline std::string ScenarioDir() {
  return std::string(DYNOJEPP_SOURCE_DIR) + "/data/scenarios";
}

}  // namespace testing
}  // namespace sim
}  // namespace dynojepp

#endif  // DYNOJEPP_TEST_SIM_TEST_GRIDS_H_

#include "dynojepp/map/synthetic_maps.h"

#include <cmath>

namespace dynojepp {

OccupancyGrid MakeEmptyGrid(double width_m,
                            double height_m,
                            double resolution) {
  OccupancyGrid g;
  g.resolution = resolution;
  g.width = static_cast<int>(std::lround(width_m / resolution));
  g.height = static_cast<int>(std::lround(height_m / resolution));
  g.cells.assign(static_cast<size_t>(g.width) * g.height, CellState::kFree);
  return g;
}

void FillRectangle(OccupancyGrid* grid,
                   double x0,
                   double y0,
                   double x1,
                   double y1,
                   CellState state) {
  for (int r = 0; r < grid->height; ++r) {
    const double y = grid->CellCenterY(r);
    if (y < y0 || y > y1) continue;
    for (int c = 0; c < grid->width; ++c) {
      const double x = grid->CellCenterX(c);
      if (x >= x0 && x <= x1) grid->At(r, c) = state;
    }
  }
}

OccupancyGrid MakeSyntheticWarehouse() {
  OccupancyGrid g = MakeEmptyGrid(20.0, 14.0);
  FillRectangle(&g, 0.0, 0.0, 20.0, 0.3);
  FillRectangle(&g, 0.0, 13.7, 20.0, 14.0);
  FillRectangle(&g, 0.0, 0.0, 0.3, 14.0);
  FillRectangle(&g, 19.7, 0.0, 20.0, 14.0);
  for (int row = 0; row < 3; ++row) {
    const double y0 = 3.0 + row * 3.5;
    FillRectangle(&g, 3.0, y0, 8.5, y0 + 1.0);
    FillRectangle(&g, 10.5, y0, 17.0, y0 + 1.0);
  }
  FillRectangle(&g, 12.0, 4.4, 12.5, 4.9);
  FillRectangle(&g, 6.0, 7.9, 6.4, 8.3);
  return g;
}

}  // namespace dynojepp

// Small synthetic occupancy grids for tests, benchmarks and examples, built
// in code (the project's drawn warehouse map lives in data/maps/).
#ifndef DYNOJEPP_MAP_SYNTHETIC_MAPS_H_
#define DYNOJEPP_MAP_SYNTHETIC_MAPS_H_

#include "dynojepp/map/occupancy_grid.h"

namespace dynojepp {

// A width_m x height_m grid of free cells, origin (0, 0).
OccupancyGrid MakeEmptyGrid(double width_m,
                            double height_m,
                            double resolution = 0.05);

// Sets every cell whose centre lies in [x0, x1] x [y0, y1] to `state`.
void FillRectangle(OccupancyGrid* grid,
                   double x0,
                   double y0,
                   double x1,
                   double y1,
                   CellState state = CellState::kOccupied);

// A 20 m x 14 m warehouse-like map at 0.05 m: outer walls (0.3 m), three
// rows of two shelves (5.5 m and 6.5 m long, 1 m deep) with 2.5 m aisles
// between them, a 2 m cross aisle, and two boxes standing in the aisles,
// (12.0-12.5, 4.4-4.9) and (6.0-6.4, 7.9-8.3). Free start/goal areas: the
// corners at (1.5, 1.5) and (18, 12.5).
OccupancyGrid MakeSyntheticWarehouse();

}  // namespace dynojepp

#endif  // DYNOJEPP_MAP_SYNTHETIC_MAPS_H_

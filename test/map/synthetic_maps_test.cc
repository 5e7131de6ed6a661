#include "dynojepp/map/synthetic_maps.h"

#include "gtest/gtest.h"

namespace dynojepp {
namespace {

TEST(SyntheticMapsTest, WarehouseLayout) {
  const OccupancyGrid g = MakeSyntheticWarehouse();
  EXPECT_EQ(g.width, 400);
  EXPECT_EQ(g.height, 280);
  EXPECT_TRUE(g.IsOccupiedAt(0.1, 7.0));     // outer wall
  EXPECT_TRUE(g.IsOccupiedAt(5.0, 3.5));     // a shelf
  EXPECT_TRUE(g.IsOccupiedAt(12.2, 4.6));    // a box
  EXPECT_FALSE(g.IsOccupiedAt(1.5, 1.5));    // start corner
  EXPECT_FALSE(g.IsOccupiedAt(18.0, 12.5));  // goal corner
  EXPECT_FALSE(g.IsOccupiedAt(9.5, 7.0));    // cross aisle
}

TEST(SyntheticMapsTest, FillRectangleUsesCellCentres) {
  OccupancyGrid g = MakeEmptyGrid(1.0, 1.0, 0.1);
  FillRectangle(&g, 0.2, 0.2, 0.4, 0.3);
  int occupied = 0;
  for (CellState c : g.cells) occupied += c == CellState::kOccupied;
  EXPECT_EQ(occupied, 2 * 1);  // centres 0.25, 0.35 in x; 0.25 in y
}

}  // namespace
}  // namespace dynojepp

// The project's own warehouse map (scripts/make_warehouse_map.py) as read by
// the map_server loader.
#include <string>

#include "dynojepp/map/map_io.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

TEST(WarehouseMapTest, WarehouseMatchesTheGeneratorLayout) {
  const OccupancyGrid g = LoadOccupancyGrid(std::string(DYNOJEPP_SOURCE_DIR) + "/data/maps/warehouse.yaml");
  ASSERT_EQ(g.width, 480);
  ASSERT_EQ(g.height, 320);
  EXPECT_DOUBLE_EQ(g.resolution, 0.05);
  EXPECT_DOUBLE_EQ(g.origin_x, 0.0);
  EXPECT_DOUBLE_EQ(g.origin_y, 0.0);
  // Walls, the interior of the open area and of each aisle, shelves, boxes
  // (coordinates from scripts/make_warehouse_map.py).
  EXPECT_TRUE(g.IsOccupiedAt(0.1, 8.0));
  EXPECT_TRUE(g.IsOccupiedAt(12.0, 15.9));
  EXPECT_FALSE(g.IsOccupiedAt(0.25, 0.25));
  EXPECT_FALSE(g.IsOccupiedAt(3.0, 2.0));
  EXPECT_FALSE(g.IsOccupiedAt(6.0, 7.1));
  EXPECT_FALSE(g.IsOccupiedAt(20.0, 10.3));
  EXPECT_FALSE(g.IsOccupiedAt(20.0, 13.6));
  EXPECT_FALSE(g.IsOccupiedAt(12.0, 8.7));  // cross aisle through R2
  EXPECT_TRUE(g.IsOccupiedAt(5.0, 5.5));    // R1 west
  EXPECT_TRUE(g.IsOccupiedAt(20.0, 8.7));   // R2 east
  EXPECT_TRUE(g.IsOccupiedAt(2.25, 11.9));  // R3 west end
  EXPECT_FALSE(g.IsOccupiedAt(2.15, 11.9));
  EXPECT_TRUE(g.IsOccupiedAt(5.4, 2.6));  // B1
  EXPECT_TRUE(g.IsOccupiedAt(6.9, 6.3));  // B4
  EXPECT_FALSE(g.IsOccupiedAt(6.9, 6.65));
  EXPECT_TRUE(g.IsOccupiedAt(11.0, 9.8));  // B6
  // The generator only draws free and occupied cells.
  for (CellState c : g.cells) EXPECT_NE(c, CellState::kUnknown);
}

}  // namespace
}  // namespace dynojepp

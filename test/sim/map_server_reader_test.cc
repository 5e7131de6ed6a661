#include "dynojepp/sim/internal/map_server_reader.h"

#include <cstdio>
#include <fstream>
#include <string>

#include "dynojepp/io/key_value_file.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "test/sim/test_grids.h"

namespace dynojepp {
namespace sim {
namespace {

using ::testing::HasSubstr;

std::string TempDir() { return std::string(DYNOJEPP_BINARY_DIR) + "/test"; }

void Write(const std::string& path, const std::string& content) {
  std::ofstream out(path, std::ios::binary);
  out << content;
}

TEST(MapServerReaderTest, WarehouseMatchesTheGeneratorLayout) {
  const OccupancyGrid g = internal::ReadMapServerMap(testing::WarehouseYaml());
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

TEST(MapServerReaderTest, AsciiPgmTrinaryNegateAndFlip) {
  const std::string dir = TempDir();
  // 3 x 2 image, top row first: the top-left pixel is occupied (0), the
  // bottom-right unknown (205).
  Write(dir + "/tiny.pgm", "P2\n# comment\n3 2\n255\n0 254 254\n254 254 205\n");
  Write(dir + "/tiny.yaml",
        "image: tiny.pgm\nresolution: 0.5\norigin: [1.0, -2.0, 0.0]\n"
        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
  // map_server: p = (255 - 205) / 255 = 0.196078 is not < 0.196: unknown.
  OccupancyGrid g = internal::ReadMapServerMap(dir + "/tiny.yaml");
  ASSERT_EQ(g.width, 3);
  ASSERT_EQ(g.height, 2);
  EXPECT_EQ(g.At(1, 0), CellState::kOccupied);  // top row is row 1
  EXPECT_EQ(g.At(0, 2), CellState::kUnknown);
  EXPECT_EQ(g.At(0, 0), CellState::kFree);
  EXPECT_DOUBLE_EQ(g.origin_y, -2.0);
  Write(dir + "/tiny_negate.yaml",
        "image: tiny.pgm\nresolution: 0.5\norigin: [1.0, -2.0, 0.0]\n"
        "negate: 1\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
  g = internal::ReadMapServerMap(dir + "/tiny_negate.yaml");
  EXPECT_EQ(g.At(1, 0), CellState::kFree);
  EXPECT_EQ(g.At(0, 0), CellState::kOccupied);
}

TEST(MapServerReaderTest, MalformedInputsNameTheProblem) {
  const std::string dir = TempDir();
  Write(dir + "/bad_res.yaml",
        "image: tiny.pgm\nresolution: abc\norigin: [0, 0, 0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.25\n");
  try {
    internal::ReadMapServerMap(dir + "/bad_res.yaml");
    FAIL() << "no error";
  } catch (const ParseError& e) {
    EXPECT_THAT(e.what(), HasSubstr("bad_res.yaml:2: resolution"));
  }
  Write(dir + "/no_image.yaml",
        "resolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.25\n");
  EXPECT_THROW(internal::ReadMapServerMap(dir + "/no_image.yaml"), ParseError);
  Write(dir + "/short.pgm", "P5\n10 10\n255\nabc");
  Write(dir + "/short.yaml",
        "image: short.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.25\n");
  try {
    internal::ReadMapServerMap(dir + "/short.yaml");
    FAIL() << "no error";
  } catch (const ParseError& e) {
    EXPECT_THAT(e.what(), HasSubstr("truncated"));
  }
  Write(dir + "/missing.yaml",
        "image: nothere.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.25\n");
  try {
    internal::ReadMapServerMap(dir + "/missing.yaml");
    FAIL() << "no error";
  } catch (const ParseError& e) {
    EXPECT_THAT(e.what(), HasSubstr("missing.yaml:1: image: cannot open"));
  }
}

}  // namespace
}  // namespace sim
}  // namespace dynojepp

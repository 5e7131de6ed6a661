// Bad input to the map module beyond map_io_test.cc's
// MalformedFilesNameFileAndField: lookups far outside the grid or at NaN
// (the planners' and the simulator's "pose outside the map"), and map files
// that are empty, binary, truncated or lie about their size.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include "dynojepp/map/esdf.h"
#include "dynojepp/map/map_io.h"
#include "dynojepp/map/occupancy_grid.h"
#include "dynojepp/map/synthetic_maps.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Outside the map counts as occupied, however far outside: cell indices
// saturate instead of overflowing the double -> int conversion.
TEST(MapBadInput, LookupsFarOutsideOrAtNaNAreOccupied) {
  const OccupancyGrid g = MakeEmptyGrid(4.0, 3.0);
  ASSERT_FALSE(g.IsOccupiedAt(2.0, 1.5));
  for (double x :
       {-1e300, -1e12, -0.01, 4.01, 1e12, 1e300, kInf, -kInf, kNaN}) {
    SCOPED_TRACE(x);
    EXPECT_TRUE(g.IsOccupiedAt(x, 1.5));
    EXPECT_TRUE(g.IsOccupiedAt(2.0, x));
    EXPECT_FALSE(g.InBounds(g.CellRow(x), g.CellCol(x)));
  }
  // The saturated indices stay far outside the grid and leave room for
  // neighbour arithmetic (index +- 1) without overflow.
  EXPECT_EQ(g.CellCol(1e300), 1000000000);
  EXPECT_EQ(g.CellCol(-1e300), -1000000000);
  EXPECT_EQ(g.CellRow(kNaN), -1000000000);
  EXPECT_EQ(g.CellCol(2.0), 40);  // unchanged inside
}

TEST(MapBadInput, EsdfFarOutsideIsNegativeAndNaNStaysNaN) {
  const OccupancyGrid g = MakeEmptyGrid(4.0, 3.0);
  const Esdf esdf(g);
  Eigen::Vector2d gradient;
  EXPECT_GT(esdf.Evaluate(2.0, 1.5, &gradient), 1.0);
  // Outside: minus (at least) the distance to the map.
  EXPECT_LT(esdf.Evaluate(-10.0, 1.5, &gradient), -9.0);
  EXPECT_LT(esdf.Evaluate(2.0, 1e6, &gradient), -0.9e6);
  EXPECT_TRUE(gradient.allFinite());
  EXPECT_LT(esdf.Evaluate(1e300, 1e300, &gradient), 0.0);  // -inf allowed
  EXPECT_TRUE(std::isnan(esdf.Evaluate(kNaN, 1.5, &gradient)));
  EXPECT_TRUE(std::isnan(esdf.Evaluate(2.0, kNaN, &gradient)));
  EXPECT_TRUE(std::isnan(esdf.Sample(kNaN, kNaN)));
}

class MapFilesBadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(DYNOJEPP_BINARY_DIR) / "test_tmp" / "map_bad_input" /
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  std::string Write(const std::string& name, const std::string& bytes) {
    std::ofstream out(dir_ / name, std::ios::binary);
    out << bytes;
    return (dir_ / name).string();
  }
  std::string ErrorOf(const std::string& yaml_path) {
    try {
      LoadMapServerMap(yaml_path);
    } catch (const ParseError& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

const char kYaml[] =
    "image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 0\n"
    "occupied_thresh: 0.65\nfree_thresh: 0.196\n";

TEST_F(MapFilesBadInput, EmptyBinaryAndTabbedYamlNameTheFile) {
  Write("m.pgm", std::string("P5\n2 1\n255\n") + '\xfe' + '\x00');
  const std::string empty = Write("empty.yaml", "");
  EXPECT_THAT(ErrorOf(empty), HasSubstr("empty.yaml: missing field 'image'"));
  const std::string binary =
      Write("binary.yaml", std::string("image: m.pgm\n\0\x01\x02", 16));
  EXPECT_THAT(ErrorOf(binary), HasSubstr("binary.yaml:2: binary data"));
  const std::string tabs = Write("tabs.yaml", "\timage: m.pgm\n");
  EXPECT_THAT(ErrorOf(tabs), HasSubstr("tabs.yaml:1: tabs"));
  const std::string dup = Write("dup.yaml", std::string(kYaml) + "image: x\n");
  // map_server (yaml-cpp) rejects duplicated keys; so do we? No: the first
  // one wins, as documented by KeyValueFile::Find. The image is m.pgm.
  EXPECT_EQ(ErrorOf(dup), "");
  EXPECT_EQ(LoadMapServerMap(dup).grid.width, 2);
}

TEST_F(MapFilesBadInput, ImagesThatLieAboutTheirSizeAreErrors) {
  const std::string yaml = Write("map.yaml", kYaml);
  const struct {
    const char* what;
    std::string pgm;
  } cases[] = {
      {"truncated", std::string("P5\n4 4\n255\n") + std::string(7, '\xfe')},
      {"huge header", std::string("P5\n60000 60000\n255\n") + "\xfe\xfe"},
      {"zero size", std::string("P5\n0 0\n255\n")},
      {"bad maxval", std::string("P5\n2 1\n0\n") + "\x01\x01"},
      {"empty file", ""},
      {"not an image", "hello world\n"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.what);
    Write("m.pgm", c.pgm);
    EXPECT_THAT(ErrorOf(yaml), HasSubstr("map.yaml:1: image: cannot"));
  }
  // A directory where the image should be.
  fs::remove(dir_ / "m.pgm");
  fs::create_directory(dir_ / "m.pgm");
  EXPECT_THAT(ErrorOf(yaml), HasSubstr("map.yaml:1: image: cannot"));
}

}  // namespace
}  // namespace dynojepp

// Bad input to the map module beyond map_io_test.cc's
// MalformedFilesNameFileAndField: lookups far outside the grid or at NaN
// (the planners' and the simulator's "pose outside the map"), and map files
// that are empty, binary, truncated or lie about their size.
#include <cmath>
#include <cstdint>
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
using ::testing::Not;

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

// Finite but beyond kMaxMapLength (1e6 m).
TEST_F(MapFilesBadInput, HugeOriginOrResolutionIsAnError) {
  Write("m.pgm", std::string("P5\n2 1\n255\n") + '\xfe' + '\x00');
  const std::string origin =
      Write("origin.yaml",
            "image: m.pgm\nresolution: 0.1\norigin: [1e300, 0, 0]\nnegate: 0\n"
            "occupied_thresh: 0.65\nfree_thresh: 0.196\n");
  EXPECT_THAT(
      ErrorOf(origin),
      HasSubstr("origin.yaml:3: origin: x and y must be at most 1e6 m"));
  const std::string resolution =
      Write("resolution.yaml",
            "image: m.pgm\nresolution: 2e6\norigin: [0, 0, 0]\nnegate: 0\n"
            "occupied_thresh: 0.65\nfree_thresh: 0.196\n");
  EXPECT_THAT(
      ErrorOf(resolution),
      HasSubstr("resolution.yaml:2: resolution: must be at most 1e6 m"));
  const std::string fine =
      Write("fine.yaml",
            "image: m.pgm\nresolution: 0.1\norigin: [-1e6, 1e6, 0]\nnegate: 0\n"
            "occupied_thresh: 0.65\nfree_thresh: 0.196\n");
  EXPECT_EQ(ErrorOf(fine), "");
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

// A header claiming more than kMaxMapImagePixels is refused before anything
// is decoded or allocated (OpenCV would allocate a 20000 x 20000 image,
// 4e8 pixels, under its own 2^30 cap, before finding the data missing).
TEST_F(MapFilesBadInput, ImagesLargerThanTheLimitAreRefusedFromTheHeader) {
  const std::string yaml = Write("map.yaml", kYaml);
  const auto be32 = [](std::uint32_t v) {
    std::string s(4, '\0');
    for (int i = 0; i < 4; ++i) s[i] = static_cast<char>(v >> (24 - 8 * i));
    return s;
  };
  const std::string png_head = std::string("\x89PNG\r\n\x1a\n", 8) + be32(13) +
                               "IHDR" + be32(100000) + be32(100000) +
                               std::string("\x08\x00\0\0\0", 5);
  const struct {
    const char* what;
    std::string bytes;
    const char* size;
  } cases[] = {
      {"pgm", "P5\n100000 100000\n255\n", "100000 x 100000"},
      {"pgm with comments",
       "P5\n# a comment\n20000\n# more\n20000 255\n",
       "20000 x 20000"},
      {"ascii pgm", "P2 8193 8192 255 0 0 0\n", "8193 x 8192"},
      {"pam",
       "P7\nWIDTH 70000\nHEIGHT 1000\nDEPTH 1\nMAXVAL 255\n"
       "TUPLTYPE GRAYSCALE\nENDHDR\n",
       "70000 x 1000"},
      {"png", png_head, "100000 x 100000"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.what);
    Write("m.pgm", c.bytes);
    EXPECT_THAT(
        ErrorOf(yaml),
        HasSubstr(std::string("map.yaml:1: image: cannot load image '") +
                  (dir_ / "m.pgm").string() + "': " + c.size +
                  " pixels is more than the limit of 67108864"));
  }
  // At the limit (8192 x 8192) the header passes; the missing data is the
  // decoder's error.
  Write("m.pgm", "P5\n8192 8192\n255\n\xfe");
  const std::string at_limit = ErrorOf(yaml);
  EXPECT_THAT(at_limit, HasSubstr("map.yaml:1: image: cannot decode"));
  EXPECT_THAT(at_limit, Not(HasSubstr("limit")));
}

}  // namespace
}  // namespace dynojepp

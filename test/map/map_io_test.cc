#include "dynojepp/map/map_io.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "opencv2/core.hpp"
#include "opencv2/imgcodecs.hpp"

namespace dynojepp {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class MapIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(DYNOJEPP_BINARY_DIR) / "test_tmp" / "map_io" /
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  std::string Path(const std::string& name) const {
    return (dir_ / name).string();
  }
  std::string WriteText(const std::string& name, const std::string& text) {
    std::ofstream(Path(name)) << text;
    return Path(name);
  }
  // A 3 x 2 (cols x rows) grey image: top row 0, 128, 255; bottom 254, 205, 50.
  std::string WriteSmallPgm(const std::string& name) {
    cv::Mat img(2, 3, CV_8U);
    img.at<uchar>(0, 0) = 0;
    img.at<uchar>(0, 1) = 128;
    img.at<uchar>(0, 2) = 255;
    img.at<uchar>(1, 0) = 254;
    img.at<uchar>(1, 1) = 205;
    img.at<uchar>(1, 2) = 50;
    EXPECT_TRUE(cv::imwrite(Path(name), img));
    return Path(name);
  }
  fs::path dir_;
};

const char kYaml[] =
    "image: small.pgm\n"
    "resolution: 0.1\n"
    "origin: [1.0, -2.0, 0.0]\n"
    "negate: 0\n"
    "occupied_thresh: 0.65\n"
    "free_thresh: 0.196\n";

// An independent statement of map_server's trinary rule for one grey value.
std::int8_t TrinaryReference(int grey,
                             bool negate,
                             double occ_th,
                             double free_th) {
  const double shade = grey / 255.0;
  const double occ = negate ? shade : 1.0 - shade;
  if (occ > occ_th) return 100;
  if (occ < free_th) return 0;
  return -1;
}

TEST_F(MapIoTest, ReadsTrinaryAndFlipsRows) {
  WriteSmallPgm("small.pgm");
  const MapServerMap map = LoadMapServerMap(WriteText("map.yaml", kYaml));
  ASSERT_EQ(map.grid.width, 3);
  ASSERT_EQ(map.grid.height, 2);
  EXPECT_DOUBLE_EQ(map.grid.resolution, 0.1);
  EXPECT_DOUBLE_EQ(map.grid.origin_x, 1.0);
  EXPECT_DOUBLE_EQ(map.grid.origin_y, -2.0);
  EXPECT_EQ(map.metadata.mode, MapMode::kTrinary);
  // Grid row 0 is the image's bottom row.
  const std::vector<std::int8_t> expected = {0,
                                             -1,
                                             100,  // 254 205 50
                                             100,
                                             -1,
                                             0};  // 0 128 255
  EXPECT_EQ(map.occupancy, expected);
  EXPECT_EQ(map.grid.At(0, 0), CellState::kFree);
  EXPECT_EQ(map.grid.At(0, 1), CellState::kUnknown);
  EXPECT_EQ(map.grid.At(0, 2), CellState::kOccupied);
  EXPECT_EQ(map.grid.At(1, 0), CellState::kOccupied);
  EXPECT_EQ(map.grid.At(1, 2), CellState::kFree);
  // World lookup: the top-left pixel is at x in [1.0, 1.1), y in [-1.9, -1.8).
  EXPECT_TRUE(map.grid.IsOccupiedAt(1.05, -1.85));
  EXPECT_FALSE(map.grid.IsOccupiedAt(1.05, -1.95));
}

TEST_F(MapIoTest, TrinaryThresholdsAreStrictForEveryGreyValue) {
  // All 256 grey values, both negate settings, against the reference rule;
  // thresholds chosen next to grey values (occ = 1 - 51/255 ~ 0.8).
  cv::Mat img(1, 256, CV_8U);
  for (int g = 0; g < 256; ++g) img.at<uchar>(0, g) = g;
  ASSERT_TRUE(cv::imwrite(Path("ramp.pgm"), img));
  for (int negate = 0; negate < 2; ++negate) {
    const double occ_th = 0.8;
    const double free_th = 0.2;
    WriteText("ramp.yaml",
              "image: ramp.pgm\nresolution: 0.05\n"
              "origin: [0, 0, 0]\nnegate: " +
                  std::to_string(negate) +
                  "\noccupied_thresh: 0.8\nfree_thresh: 0.2\n");
    const MapServerMap map = LoadMapServerMap(Path("ramp.yaml"));
    for (int g = 0; g < 256; ++g) {
      EXPECT_EQ(map.occupancy[g],
                TrinaryReference(g, negate == 1, occ_th, free_th))
          << "grey " << g << " negate " << negate;
    }
  }
}

TEST_F(MapIoTest, ScaleAndRawModes) {
  cv::Mat img(1, 4, CV_8U);
  img.at<uchar>(0, 0) = 0;    // occ 1
  img.at<uchar>(0, 1) = 255;  // occ 0
  img.at<uchar>(0, 2) = 128;  // occ 0.498
  img.at<uchar>(0, 3) = 50;   // occ 0.804
  ASSERT_TRUE(cv::imwrite(Path("s.pgm"), img));
  WriteText("scale.yaml",
            "image: s.pgm\nmode: scale\nresolution: 0.05\norigin: [0,0,0]\n"
            "negate: 0\noccupied_thresh: 0.9\nfree_thresh: 0.1\n");
  MapServerMap map = LoadMapServerMap(Path("scale.yaml"));
  const double occ2 = 1.0 - 128.0 / 255.0;
  const double occ3 = 1.0 - 50.0 / 255.0;
  EXPECT_EQ(map.occupancy[0], 100);
  EXPECT_EQ(map.occupancy[1], 0);
  EXPECT_EQ(map.occupancy[2], std::rint((occ2 - 0.1) / 0.8 * 100));
  EXPECT_EQ(map.occupancy[3], std::rint((occ3 - 0.1) / 0.8 * 100));
  EXPECT_EQ(map.grid.At(0, 2), CellState::kUnknown);

  WriteText("raw.yaml",
            "image: s.pgm\nmode: raw\nresolution: 0.05\norigin: [0,0,0]\n"
            "negate: 0\noccupied_thresh: 0.9\nfree_thresh: 0.1\n");
  map = LoadMapServerMap(Path("raw.yaml"));
  EXPECT_EQ(map.occupancy[0], 0);
  EXPECT_EQ(map.occupancy[1], -1);  // 255 > 100
  EXPECT_EQ(map.occupancy[2], -1);  // 128 > 100
  EXPECT_EQ(map.occupancy[3], 50);
}

TEST_F(MapIoTest, ColourAndAlphaPixelsAverageLikeMapServer) {
  MapMetadata m;
  m.occupied_thresh = 0.65;
  m.free_thresh = 0.196;
  // Mean of colour channels.
  EXPECT_EQ(MapServerPixelValue(m, {1.0, 1.0, 0.0}, 1.0, false), -1);
  EXPECT_EQ(MapServerPixelValue(m, {1.0, 1.0, 1.0}, 1.0, false), 0);
  // Trinary averages alpha in: a transparent white pixel becomes 3/4 shade.
  EXPECT_EQ(MapServerPixelValue(m, {1.0}, 0.0, true), -1);
  EXPECT_EQ(MapServerPixelValue(m, {1.0}, 1.0, true), 0);
  // Scale: anything not opaque is unknown.
  m.mode = MapMode::kScale;
  EXPECT_EQ(MapServerPixelValue(m, {1.0}, 0.99, true), -1);
  EXPECT_EQ(MapServerPixelValue(m, {1.0}, 1.0, true), 0);

  // An RGB PNG goes through the same rule.
  cv::Mat img(1, 2, CV_8UC3);
  img.at<cv::Vec3b>(0, 0) = cv::Vec3b(255, 255, 255);
  img.at<cv::Vec3b>(0, 1) = cv::Vec3b(0, 0, 30);
  ASSERT_TRUE(cv::imwrite(Path("c.png"), img));
  WriteText("c.yaml",
            "image: c.png\nresolution: 0.05\norigin: [0,0,0]\n"
            "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
  const MapServerMap map = LoadMapServerMap(Path("c.yaml"));
  EXPECT_EQ(map.occupancy[0], 0);
  EXPECT_EQ(map.occupancy[1], 100);
}

TEST_F(MapIoTest, SixteenBitAndAlphaImagesThroughTheLoader) {
  // 16-bit grey: shade = value / 65535.
  cv::Mat grey16(1, 3, CV_16U);
  grey16.at<std::uint16_t>(0, 0) = 65535;  // free
  grey16.at<std::uint16_t>(0, 1) = 0;      // occupied
  grey16.at<std::uint16_t>(0, 2) = 40000;  // occ 0.39: unknown
  ASSERT_TRUE(cv::imwrite(Path("g16.png"), grey16));
  WriteText("g16.yaml",
            "image: g16.png\nresolution: 0.05\norigin: [0,0,0]\n"
            "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
  MapServerMap map = LoadMapServerMap(Path("g16.yaml"));
  EXPECT_EQ(map.occupancy, (std::vector<std::int8_t>{0, 100, -1}));

  // BGRA: trinary averages alpha with the colour channels, scale marks
  // non-opaque pixels unknown.
  cv::Mat bgra(1, 2, CV_8UC4);
  bgra.at<cv::Vec4b>(0, 0) = cv::Vec4b(255, 255, 255, 0);    // white, clear
  bgra.at<cv::Vec4b>(0, 1) = cv::Vec4b(255, 255, 255, 255);  // white, opaque
  ASSERT_TRUE(cv::imwrite(Path("a.png"), bgra));
  WriteText("a.yaml",
            "image: a.png\nresolution: 0.05\norigin: [0,0,0]\n"
            "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
  map = LoadMapServerMap(Path("a.yaml"));
  // (3 * 255 + 0) / 4 / 255 = 0.75: occ 0.25, between the thresholds.
  EXPECT_EQ(map.occupancy, (std::vector<std::int8_t>{-1, 0}));
  WriteText("a_scale.yaml",
            "image: a.png\nmode: scale\nresolution: 0.05\norigin: [0,0,0]\n"
            "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
  map = LoadMapServerMap(Path("a_scale.yaml"));
  EXPECT_EQ(map.occupancy, (std::vector<std::int8_t>{-1, 0}));
  // negate: true (YAML bool) is accepted as map_server does.
  WriteText("neg.yaml",
            "image: g16.png\nresolution: 0.05\norigin: [0,0,0]\n"
            "negate: true\noccupied_thresh: 0.65\nfree_thresh: 0.196\n");
  map = LoadMapServerMap(Path("neg.yaml"));
  EXPECT_EQ(map.occupancy, (std::vector<std::int8_t>{100, 0, -1}));
}

TEST_F(MapIoTest, WriterRoundTrips) {
  std::mt19937 rng(7);
  OccupancyGrid grid;
  grid.width = 23;
  grid.height = 17;
  grid.resolution = 0.05;
  grid.origin_x = -3.25;
  grid.origin_y = 1.5;
  grid.cells.resize(grid.width * grid.height);
  for (auto& c : grid.cells) c = static_cast<CellState>(rng() % 3);
  const std::string yaml = SaveMapServerMap(grid, Path("saved"));
  const MapServerMap map = LoadMapServerMap(yaml);
  EXPECT_EQ(map.grid.width, grid.width);
  EXPECT_EQ(map.grid.height, grid.height);
  EXPECT_DOUBLE_EQ(map.grid.resolution, grid.resolution);
  EXPECT_DOUBLE_EQ(map.grid.origin_x, grid.origin_x);
  EXPECT_DOUBLE_EQ(map.grid.origin_y, grid.origin_y);
  EXPECT_EQ(map.grid.cells, grid.cells);
}

TEST_F(MapIoTest, MalformedFilesNameFileAndField) {
  WriteSmallPgm("small.pgm");
  struct Case {
    std::string yaml;
    std::string field;
  };
  const std::string base = kYaml;
  auto without = [&](const std::string& key) {
    std::string out;
    std::istringstream in(base);
    std::string line;
    while (std::getline(in, line)) {
      if (line.rfind(key + ":", 0) != 0) out += line + "\n";
    }
    return out;
  };
  auto replace = [&](const std::string& key, const std::string& value) {
    return without(key) + key + ": " + value + "\n";
  };
  const std::vector<Case> cases = {
      {without("image"), "image"},
      {without("resolution"), "resolution"},
      {without("origin"), "origin"},
      {without("negate"), "negate"},
      {without("occupied_thresh"), "occupied_thresh"},
      {without("free_thresh"), "free_thresh"},
      {replace("resolution", "0"), "resolution"},
      {replace("resolution", "-0.05"), "resolution"},
      {replace("resolution", "nan"), "resolution"},
      {replace("resolution", "abc"), "resolution"},
      {replace("origin", "[0, nan, 0]"), "origin"},
      {replace("origin", "[0, 0]"), "origin"},
      {replace("origin", "[0, 0, 0.5]"), "origin"},
      {replace("occupied_thresh", "1.5"), "occupied_thresh"},
      {replace("free_thresh", "0.7"), "free_thresh"},
      {replace("free_thresh", "-0.1"), "free_thresh"},
      {replace("free_thresh", "inf"), "free_thresh"},
      {replace("negate", "maybe"), "negate"},
      {base + "mode: fancy\n", "mode"},
      {replace("image", "missing.pgm"), "image"},
      {replace("image", "map.yaml"), "image"},  // not an image
      {replace("image", "''"), "image"},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    const std::string path = WriteText("map.yaml", cases[i].yaml);
    try {
      LoadMapServerMap(path);
      ADD_FAILURE() << "case " << i << " loaded:\n" << cases[i].yaml;
    } catch (const ParseError& e) {
      EXPECT_THAT(e.what(), HasSubstr(path)) << "case " << i;
      EXPECT_THAT(e.what(), HasSubstr(cases[i].field)) << "case " << i;
    }
  }
  EXPECT_THROW(LoadMapServerMap(Path("no_such.yaml")), ParseError);
}

// The real ROS maps in the shared data folder (never copied into the repo).
class RealMapsTest : public ::testing::TestWithParam<const char*> {};

TEST_P(RealMapsTest, Loads) {
  const fs::path path = fs::path(DYNOJEPP_SOURCE_DIR) / ".." / "shared" /
                        "data" / "maps" / GetParam();
  if (!fs::exists(path)) GTEST_SKIP() << path << " not present";
  const MapServerMap map = LoadMapServerMap(path.string());
  EXPECT_GT(map.grid.width, 100);
  EXPECT_GT(map.grid.height, 100);
  int free = 0;
  int occupied = 0;
  for (CellState c : map.grid.cells) {
    free += c == CellState::kFree;
    occupied += c == CellState::kOccupied;
  }
  // Every real map has a substantial free area and walls.
  EXPECT_GT(free, static_cast<int>(map.grid.cells.size()) / 20);
  EXPECT_GT(occupied, 100);
  // The grid agrees with the trinary reference pixel by pixel (grey images).
  const cv::Mat img = cv::imread(map.metadata.image_path, cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(img.empty());
  if (cv::imread(map.metadata.image_path, cv::IMREAD_UNCHANGED).channels() ==
      1) {
    for (int y = 0; y < img.rows; y += 7) {
      for (int x = 0; x < img.cols; x += 5) {
        ASSERT_EQ(map.occupancy[(img.rows - 1 - y) * img.cols + x],
                  TrinaryReference(img.at<uchar>(y, x),
                                   map.metadata.negate,
                                   map.metadata.occupied_thresh,
                                   map.metadata.free_thresh))
            << GetParam() << " pixel " << x << "," << y;
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(SharedData,
                         RealMapsTest,
                         ::testing::Values("nav2/depot.yaml",
                                           "nav2/tb3_sandbox.yaml",
                                           "nav2/warehouse.yaml",
                                           "aws_small_warehouse/map.yaml"));

}  // namespace
}  // namespace dynojepp

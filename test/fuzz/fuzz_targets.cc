#include "fuzz_targets.h"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "dynojepp/eval/experiment_table.h"
#include "dynojepp/io/key_value_file.h"
#include "dynojepp/io/measurement_dataset.h"
#include "dynojepp/io/tum_writer.h"
#include "dynojepp/io/vdo_dataset.h"
#include "dynojepp/map/map_io.h"
#include "dynojepp/sim/scenario.h"
#include "opencv2/core.hpp"
#include "opencv2/imgcodecs.hpp"

#ifndef DYNOJEPP_SOURCE_DIR
#error "DYNOJEPP_SOURCE_DIR must be defined (the map of the scenario target)"
#endif

namespace dynojepp {
namespace fuzz {
namespace {

namespace fs = std::filesystem;

// One scratch directory per process, removed at exit.
const std::string& ScratchRoot() {
  static const std::string root = [] {
    std::string templ =
        (fs::temp_directory_path() / "dynojepp_fuzz_XXXXXX").string();
    if (::mkdtemp(templ.data()) == nullptr) {
      throw std::runtime_error("mkdtemp failed");
    }
    static const std::string copy = templ;
    std::atexit([] {
      std::error_code ec;
      fs::remove_all(copy, ec);
    });
    return templ;
  }();
  return root;
}

// An empty directory <scratch>/<name> (recreated on every call).
std::string FreshDir(const std::string& name) {
  const std::string dir = ScratchRoot() + "/" + name;
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir);
  return dir;
}

void WriteFile(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error("cannot write " + path);
}

std::string AsString(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

// Writes segment i to dir/files[i] (creating sub-folders).
void WriteSegments(const std::string& dir,
                   const std::vector<std::string>& files,
                   const std::uint8_t* data,
                   std::size_t size) {
  const std::vector<std::string> segments = SplitSegments(data, size);
  for (std::size_t i = 0; i < segments.size() && i < files.size(); ++i) {
    const fs::path path = fs::path(dir) / files[i];
    fs::create_directories(path.parent_path());
    WriteFile(path.string(), segments[i]);
  }
}

const std::vector<std::string> kMeasurementFiles = {"dataset.yaml",
                                                    "frames.txt",
                                                    "odometry.txt",
                                                    "points.txt",
                                                    "gps.txt",
                                                    "velocity.txt",
                                                    "groundtruth.txt",
                                                    "objects_gt.txt"};

const std::vector<std::string> kVdoFiles = {"calibration.yaml",
                                            "times.txt",
                                            "pose_gt.txt",
                                            "object_pose.txt",
                                            "semantic/000000.txt",
                                            "semantic/000001.txt"};

// Images shared by every VDO input: two 4x3 frames (8-bit BGR, 16-bit depth).
const std::string& VdoImages() {
  static const std::string dir = [] {
    const std::string d = FreshDir("vdo_images");
    fs::create_directories(d + "/image_0");
    fs::create_directories(d + "/depth");
    for (int i = 0; i < 2; ++i) {
      const std::string name = i == 0 ? "000000.png" : "000001.png";
      cv::Mat rgb(3, 4, CV_8UC3, cv::Scalar(10 * i, 20, 30));
      cv::Mat depth(3, 4, CV_16UC1, cv::Scalar(1000 + i));
      depth.at<unsigned short>(0, 0) = 0;  // an invalid pixel
      cv::imwrite(d + "/image_0/" + name, rgb);
      cv::imwrite(d + "/depth/" + name, depth);
    }
    return d;
  }();
  return dir;
}

// A 6x4 trinary PGM for the YAML target ("image: map.pgm").
const std::string& MapImageDir() {
  static const std::string dir = [] {
    const std::string d = FreshDir("map_image");
    std::string pgm = "P5\n6 4\n255\n";
    const unsigned char pixels[24] = {254, 254, 0,   0,   205, 254,  //
                                      254, 0,   254, 254, 205, 254,  //
                                      254, 254, 254, 0,   254, 254,  //
                                      0,   254, 205, 254, 254, 0};
    pgm.append(reinterpret_cast<const char*>(pixels), sizeof(pixels));
    WriteFile(d + "/map.pgm", pgm);
    return d;
  }();
  return dir;
}

// The warehouse map for scenario validation (the scenarios' own map).
const OccupancyGrid& WarehouseMap() {
  static const OccupancyGrid map = LoadOccupancyGrid(
      std::string(DYNOJEPP_SOURCE_DIR) + "/data/maps/warehouse.yaml");
  return map;
}

}  // namespace

std::vector<std::string> SplitSegments(const std::uint8_t* data,
                                       std::size_t size) {
  const std::string text = AsString(data, size);
  static const std::string kSeparator = "\n%%\n";
  std::vector<std::string> out;
  std::size_t begin = 0;
  while (true) {
    const std::size_t at = text.find(kSeparator, begin);
    if (at == std::string::npos) {
      out.push_back(text.substr(begin));
      return out;
    }
    out.push_back(text.substr(begin, at - begin + 1));  // keep the '\n'
    begin = at + kSeparator.size();
  }
}

bool FuzzKeyValue(const std::uint8_t* data, std::size_t size) {
  try {
    const KeyValueFile f = KeyValueFile::Parse(AsString(data, size), "f.yaml");
    for (const KeyValueEntry& e : f.entries()) {
      try {
        f.ToDouble(e);
      } catch (const ParseError&) {
      }
      try {
        f.ToInt(e);
      } catch (const ParseError&) {
      }
      try {
        f.ToBool(e);
      } catch (const ParseError&) {
      }
      try {
        f.ToDoubles(e);
      } catch (const ParseError&) {
      }
      if (f.Find(e.key) == nullptr && e.indent == 0) std::abort();
    }
    return true;
  } catch (const ParseError&) {
    return false;
  }
}

bool FuzzScenario(const std::uint8_t* data, std::size_t size) {
  const OccupancyGrid& map = WarehouseMap();
  try {
    const sim::Scenario s =
        sim::ParseScenario(AsString(data, size), "/scenarios/s.yaml");
    sim::ValidateScenario(s, map);
    return true;
  } catch (const ParseError&) {
    return false;
  }
}

// A grid whose size does not match its cells would be silently wrong.
void CheckGrid(const MapServerMap& m) {
  if (m.grid.width <= 0 || m.grid.height <= 0 ||
      m.grid.cells.size() !=
          static_cast<std::size_t>(m.grid.width) * m.grid.height ||
      m.occupancy.size() != m.grid.cells.size() || !(m.grid.resolution > 0.0)) {
    std::abort();
  }
}

bool FuzzMapYaml(const std::uint8_t* data, std::size_t size) {
  const std::string yaml = MapImageDir() + "/map.yaml";
  WriteFile(yaml, AsString(data, size));
  try {
    CheckGrid(LoadMapServerMap(yaml));
    return true;
  } catch (const ParseError&) {
    return false;
  }
}

bool FuzzMapImage(const std::uint8_t* data, std::size_t size) {
  const std::string dir = FreshDir("map_fuzzed_image");
  WriteFile(dir + "/map.yaml",
            "image: map.pgm\nmode: trinary\nresolution: 0.05\n"
            "origin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\n"
            "free_thresh: 0.196\n");
  WriteFile(dir + "/map.pgm", AsString(data, size));
  try {
    CheckGrid(LoadMapServerMap(dir + "/map.yaml"));
    return true;
  } catch (const ParseError&) {
    return false;
  }
}

bool FuzzMeasurementDataset(const std::uint8_t* data, std::size_t size) {
  const std::string dir = FreshDir("measurements");
  WriteSegments(dir, kMeasurementFiles, data, size);
  MeasurementDataset d;
  try {
    d = ReadMeasurementDataset(dir);
  } catch (const ParseError&) {
    return false;
  }
  for (const DatasetFrame& frame : d.frames) ToFrameInput(d.noise, frame);
  // What the reader accepts the writer must write and read back the same.
  // (The writer throws std::invalid_argument otherwise: a fuzz finding.)
  const std::string copy = FreshDir("measurements_copy");
  WriteMeasurementDataset(d, copy);
  const MeasurementDataset again = ReadMeasurementDataset(copy);
  if (again.frames.size() != d.frames.size() || again.name != d.name ||
      again.map != d.map || again.object_ids != d.object_ids) {
    std::abort();
  }
  return true;
}

bool FuzzVdoDataset(const std::uint8_t* data, std::size_t size) {
  const std::string images = VdoImages();
  const std::string dir = FreshDir("vdo");
  fs::create_directory_symlink(images + "/image_0", dir + "/image_0");
  fs::create_directory_symlink(images + "/depth", dir + "/depth");
  fs::create_directories(dir + "/semantic");
  WriteSegments(dir, kVdoFiles, data, size);
  bool accepted = false;
  for (const bool require_gt : {true, false}) {
    try {
      VdoDataset::Options options;
      options.require_ground_truth = require_gt;
      const VdoDataset d = VdoDataset::Open(dir, options);
      for (int i = 0; i < d.size(); ++i) d.Load(i);
      accepted = accepted || require_gt;
    } catch (const ParseError&) {
    }
  }
  return accepted;
}

bool FuzzTum(const std::uint8_t* data, std::size_t size) {
  try {
    ParseTum(AsString(data, size), "t.txt");
    return true;
  } catch (const ParseError&) {
    return false;
  }
}

bool FuzzResultsCsv(const std::uint8_t* data, std::size_t size) {
  try {
    const std::vector<ResultRow> rows =
        ParseResultsCsv(AsString(data, size), "r.csv");
    MergeResults({rows, rows});
    return true;
  } catch (const ParseError&) {
    return false;
  }
}

const std::vector<Target>& Targets() {
  static const std::vector<Target> targets = {
      {"key_value", &FuzzKeyValue, {}},
      {"scenario", &FuzzScenario, {}},
      {"map_yaml", &FuzzMapYaml, {}},
      {"map_image", &FuzzMapImage, {}},
      {"measurement_dataset", &FuzzMeasurementDataset, kMeasurementFiles},
      {"vdo_dataset", &FuzzVdoDataset, kVdoFiles},
      {"tum", &FuzzTum, {}},
      {"results_csv", &FuzzResultsCsv, {}},
  };
  return targets;
}

const Target* FindTarget(const std::string& name) {
  for (const Target& t : Targets()) {
    if (name == t.name) return &t;
  }
  return nullptr;
}

}  // namespace fuzz
}  // namespace dynojepp

#include "dynojepp/map/map_io.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "opencv2/core.hpp"
#include "opencv2/imgcodecs.hpp"

namespace dynojepp {
namespace {

std::string DirectoryOf(const std::string& path) {
  const auto slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

std::string BaseName(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

bool ParseNegate(const KeyValueFile& file, const KeyValueEntry& e) {
  // map_server reads negate as an int (non-zero = true), falling back to a
  // YAML bool.
  const std::string& v = e.value;
  if (v == "true" || v == "True" || v == "TRUE") return true;
  if (v == "false" || v == "False" || v == "FALSE") return false;
  try {
    return file.ToInt(e) != 0;
  } catch (const ParseError&) {
    file.Fail(e, "expected 0, 1, true or false, got '" + v + "'");
  }
}

MapMode ParseMode(const KeyValueFile& file, const KeyValueEntry& e) {
  if (e.value == "trinary") return MapMode::kTrinary;
  if (e.value == "scale") return MapMode::kScale;
  if (e.value == "raw") return MapMode::kRaw;
  file.Fail(e, "expected trinary, scale or raw, got '" + e.value + "'");
}

MapMetadata ParseMetadata(const KeyValueFile& file) {
  MapMetadata m;
  const KeyValueEntry& image = file.Require("image");
  if (image.value.empty()) file.Fail(image, "empty image name");
  m.image = image.value;
  m.image_path = image.value[0] == '/'
                     ? image.value
                     : DirectoryOf(file.path()) + "/" + image.value;

  const KeyValueEntry& resolution = file.Require("resolution");
  m.resolution = file.ToDouble(resolution);
  if (!(m.resolution > 0.0)) {
    file.Fail(resolution, "must be positive, got '" + resolution.value + "'");
  }

  if (m.resolution > kMaxMapLength) {
    file.Fail(resolution,
              "must be at most 1e6 m, got '" + resolution.value + "'");
  }

  const KeyValueEntry& origin = file.Require("origin");
  const std::vector<double> o = file.ToDoubles(origin, 3);
  for (int i = 0; i < 3; ++i) m.origin[i] = o[i];
  if (std::abs(m.origin[0]) > kMaxMapLength ||
      std::abs(m.origin[1]) > kMaxMapLength) {
    file.Fail(origin, "x and y must be at most 1e6 m in magnitude");
  }
  if (std::abs(m.origin[2]) > 1e-12) {
    file.Fail(origin,
              "a non-zero origin yaw is not supported, got " +
                  std::to_string(m.origin[2]));
  }

  m.negate = ParseNegate(file, file.Require("negate"));

  const KeyValueEntry& occ = file.Require("occupied_thresh");
  const KeyValueEntry& free = file.Require("free_thresh");
  m.occupied_thresh = file.ToDouble(occ);
  m.free_thresh = file.ToDouble(free);
  if (m.occupied_thresh < 0.0 || m.occupied_thresh > 1.0) {
    file.Fail(occ, "must lie in [0, 1], got '" + occ.value + "'");
  }
  if (m.free_thresh < 0.0 || m.free_thresh > 1.0) {
    file.Fail(free, "must lie in [0, 1], got '" + free.value + "'");
  }
  if (!(m.free_thresh < m.occupied_thresh)) {
    file.Fail(free,
              "must be smaller than occupied_thresh (" + occ.value +
                  "), got '" + free.value + "'");
  }

  if (const KeyValueEntry* mode = file.Find("mode")) {
    m.mode = ParseMode(file, *mode);
  }
  return m;
}

// Width and height from a PNM (P1..P7) or PNG header, without decoding;
// false for other formats or a header that cannot be read (the decoder
// reports those).
bool ImageHeaderSize(const std::string& path,
                     std::int64_t* width,
                     std::int64_t* height) {
  std::ifstream in(path, std::ios::binary);
  char head[24] = {};
  in.read(head, sizeof(head));
  const std::streamsize n = in.gcount();
  const unsigned char* u = reinterpret_cast<const unsigned char*>(head);
  static const unsigned char kPng[8] = {
      0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (n >= 24 && std::equal(kPng, kPng + 8, u) &&
      std::string(head + 12, 4) == "IHDR") {
    const auto be32 = [u](int i) {
      return (std::int64_t{u[i]} << 24) | (std::int64_t{u[i + 1]} << 16) |
             (std::int64_t{u[i + 2]} << 8) | std::int64_t{u[i + 3]};
    };
    *width = be32(16);
    *height = be32(20);
    return true;
  }
  if (n < 2 || head[0] != 'P' || head[1] < '1' || head[1] > '7') return false;
  // PNM: magic, then width and height as decimal tokens separated by
  // whitespace and '#' comments; PAM (P7): "WIDTH w" and "HEIGHT h" lines.
  in.clear();
  in.seekg(2);
  const auto token = [&in]() {
    std::string t;
    char c;
    while (in.get(c)) {
      if (c == '#') {
        std::string rest;
        std::getline(in, rest);
        if (!t.empty()) break;
        continue;
      }
      if (std::isspace(static_cast<unsigned char>(c))) {
        if (!t.empty()) break;
        continue;
      }
      t += c;
      if (t.size() > 32) break;
    }
    return t;
  };
  const auto number = [](const std::string& t, std::int64_t* out) {
    if (t.empty() || t.size() > 18 ||
        t.find_first_not_of("0123456789") != std::string::npos) {
      return false;
    }
    *out = std::stoll(t);
    return true;
  };
  if (head[1] != '7') {
    return number(token(), width) && number(token(), height);
  }
  bool has_width = false;
  bool has_height = false;
  for (int i = 0; i < 64 && !(has_width && has_height); ++i) {
    const std::string t = token();
    if (t.empty() || t == "ENDHDR") break;
    if (t == "WIDTH") has_width = number(token(), width);
    if (t == "HEIGHT") has_height = number(token(), height);
  }
  return has_width && has_height;
}

std::string SizeLimitMessage(const std::string& path,
                             std::int64_t width,
                             std::int64_t height) {
  return "cannot load image '" + path + "': " + std::to_string(width) + " x " +
         std::to_string(height) + " pixels is more than the limit of " +
         std::to_string(kMaxMapImagePixels) + " (kMaxMapImagePixels)";
}

}  // namespace

const char* MapModeName(MapMode mode) {
  switch (mode) {
    case MapMode::kTrinary:
      return "trinary";
    case MapMode::kScale:
      return "scale";
    case MapMode::kRaw:
      return "raw";
  }
  return "unknown";
}

std::int8_t MapServerPixelValue(const MapMetadata& metadata,
                                const std::vector<double>& channels,
                                double alpha,
                                bool has_alpha,
                                double max_value) {
  // ImageMagick reports a grey pixel as red = green = blue = grey, so a grey
  // image averages three equal channels (this matters when alpha joins in).
  std::vector<double> c = channels;
  if (c.size() == 1) c.assign(3, channels[0]);
  if (metadata.mode == MapMode::kTrinary && has_alpha) c.push_back(alpha);
  double sum = 0.0;
  for (double v : c) sum += v;
  const double shade = sum / static_cast<double>(c.size()) / max_value;
  const double occ = metadata.negate ? shade : 1.0 - shade;
  switch (metadata.mode) {
    case MapMode::kTrinary:
      if (metadata.occupied_thresh < occ) return 100;
      if (occ < metadata.free_thresh) return 0;
      return -1;
    case MapMode::kScale:
      if (has_alpha && alpha < max_value) return -1;
      if (metadata.occupied_thresh < occ) return 100;
      if (occ < metadata.free_thresh) return 0;
      return static_cast<std::int8_t>(
          std::rint((occ - metadata.free_thresh) /
                    (metadata.occupied_thresh - metadata.free_thresh) * 100.0));
    case MapMode::kRaw: {
      const double percent = std::round(shade * 255.0);
      if (percent >= 0.0 && percent <= 100.0) {
        return static_cast<std::int8_t>(percent);
      }
      return -1;
    }
  }
  return -1;
}

CellState CellStateOfOccupancy(std::int8_t value) {
  if (value == 100) return CellState::kOccupied;
  if (value == 0) return CellState::kFree;
  return CellState::kUnknown;
}

MapServerMap LoadMapServerMap(const std::string& yaml_path) {
  const KeyValueFile file = KeyValueFile::Read(yaml_path);
  MapServerMap map;
  map.metadata = ParseMetadata(file);
  const MapMetadata& m = map.metadata;
  const KeyValueEntry& image_entry = file.Require("image");

  if (!std::ifstream(m.image_path, std::ios::binary)) {
    file.Fail(image_entry, "cannot open image '" + m.image_path + "'");
  }
  std::int64_t header_width = 0;
  std::int64_t header_height = 0;
  if (ImageHeaderSize(m.image_path, &header_width, &header_height) &&
      header_width >
          kMaxMapImagePixels / std::max<std::int64_t>(1, header_height)) {
    file.Fail(image_entry,
              SizeLimitMessage(m.image_path, header_width, header_height));
  }
  cv::Mat image;
  try {
    image = cv::imread(m.image_path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    file.Fail(image_entry,
              "cannot decode image '" + m.image_path + "': " + e.what());
  }
  if (image.empty() || image.rows <= 0 || image.cols <= 0) {
    file.Fail(
        image_entry,
        "cannot decode image '" + m.image_path + "' (not an image, or empty)");
  }
  if (static_cast<std::int64_t>(image.cols) >
      kMaxMapImagePixels / static_cast<std::int64_t>(image.rows)) {
    file.Fail(image_entry,
              SizeLimitMessage(m.image_path, image.cols, image.rows));
  }
  if (image.depth() != CV_8U && image.depth() != CV_16U) {
    file.Fail(
        image_entry,
        "image '" + m.image_path + "' must have 8 or 16 bits per channel");
  }
  const int nc = image.channels();
  if (nc < 1 || nc > 4) {
    file.Fail(
        image_entry,
        "image '" + m.image_path + "' has " + std::to_string(nc) + " channels");
  }
  const double max_value = image.depth() == CV_8U ? 255.0 : 65535.0;
  const bool has_alpha = nc == 2 || nc == 4;
  const int colour_channels = nc >= 3 ? 3 : 1;

  const int width = image.cols;
  const int height = image.rows;
  map.occupancy.assign(static_cast<size_t>(width) * height, -1);
  std::vector<double> channels(colour_channels);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      double raw[4] = {0, 0, 0, 0};
      for (int k = 0; k < nc; ++k) {
        raw[k] = image.depth() == CV_8U
                     ? image.ptr<std::uint8_t>(y)[x * nc + k]
                     : image.ptr<std::uint16_t>(y)[x * nc + k];
      }
      // OpenCV stores colour as B, G, R; the mean does not care.
      for (int k = 0; k < colour_channels; ++k) channels[k] = raw[k];
      const double alpha = has_alpha ? raw[nc - 1] : max_value;
      map.occupancy[static_cast<size_t>(height - 1 - y) * width + x] =
          MapServerPixelValue(m, channels, alpha, has_alpha, max_value);
    }
  }

  OccupancyGrid& g = map.grid;
  g.width = width;
  g.height = height;
  g.resolution = m.resolution;
  g.origin_x = m.origin[0];
  g.origin_y = m.origin[1];
  g.origin_yaw = m.origin[2];
  g.cells.resize(map.occupancy.size());
  for (size_t i = 0; i < g.cells.size(); ++i) {
    g.cells[i] = CellStateOfOccupancy(map.occupancy[i]);
  }
  return map;
}

OccupancyGrid LoadOccupancyGrid(const std::string& yaml_path) {
  return LoadMapServerMap(yaml_path).grid;
}

std::string SaveMapServerMap(const OccupancyGrid& grid,
                             const std::string& basename) {
  if (grid.width <= 0 || grid.height <= 0 ||
      grid.cells.size() != static_cast<size_t>(grid.width) * grid.height) {
    throw std::runtime_error("SaveMapServerMap: grid size does not match");
  }
  if (!(grid.resolution > 0.0) || !std::isfinite(grid.resolution) ||
      !std::isfinite(grid.origin_x) || !std::isfinite(grid.origin_y)) {
    throw std::runtime_error("SaveMapServerMap: invalid resolution or origin");
  }
  const std::string pgm_path = basename + ".pgm";
  const std::string yaml_path = basename + ".yaml";
  {
    std::ofstream out(pgm_path, std::ios::binary);
    if (!out) throw std::runtime_error("cannot write " + pgm_path);
    out << "P5\n# CREATOR: dynojepp " << grid.resolution << " m/pix\n"
        << grid.width << " " << grid.height << "\n255\n";
    std::vector<unsigned char> row(grid.width);
    for (int y = 0; y < grid.height; ++y) {
      const int r = grid.height - 1 - y;
      for (int c = 0; c < grid.width; ++c) {
        switch (grid.At(r, c)) {
          case CellState::kFree:
            row[c] = 254;
            break;
          case CellState::kOccupied:
            row[c] = 0;
            break;
          case CellState::kUnknown:
            row[c] = 205;
            break;
        }
      }
      out.write(reinterpret_cast<const char*>(row.data()), row.size());
    }
    if (!out) throw std::runtime_error("cannot write " + pgm_path);
  }
  {
    std::ofstream out(yaml_path);
    if (!out) throw std::runtime_error("cannot write " + yaml_path);
    std::ostringstream s;
    s.precision(15);
    s << "image: " << BaseName(pgm_path) << "\n"
      << "mode: trinary\n"
      << "resolution: " << grid.resolution << "\n"
      << "origin: [" << grid.origin_x << ", " << grid.origin_y << ", "
      << grid.origin_yaw << "]\n"
      << "negate: 0\n"
      << "occupied_thresh: 0.65\n"
      << "free_thresh: 0.196\n";
    out << s.str();
    if (!out) throw std::runtime_error("cannot write " + yaml_path);
  }
  return yaml_path;
}

}  // namespace dynojepp

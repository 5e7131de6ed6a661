#include "dynojepp/sim/internal/map_server_reader.h"

#include <cctype>
#include <fstream>
#include <sstream>
#include <vector>

#include "dynojepp/io/key_value_file.h"

namespace dynojepp {
namespace sim {
namespace internal {
namespace {

std::string DirectoryOf(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string(".") : path.substr(0, slash);
}

// Reads the next whitespace-separated header token of a PGM, skipping
// '#' comments.
bool NextToken(const std::string& data, size_t* pos, std::string* token) {
  token->clear();
  while (*pos < data.size()) {
    const char c = data[*pos];
    if (c == '#') {
      while (*pos < data.size() && data[*pos] != '\n') ++*pos;
    } else if (std::isspace(static_cast<unsigned char>(c))) {
      ++*pos;
    } else {
      break;
    }
  }
  while (*pos < data.size() &&
         !std::isspace(static_cast<unsigned char>(data[*pos]))) {
    token->push_back(data[(*pos)++]);
  }
  return !token->empty();
}

int HeaderInt(const std::string& data,
              size_t* pos,
              const std::string& path,
              const char* what) {
  std::string token;
  if (!NextToken(data, pos, &token)) {
    throw ParseError(path + ": truncated PGM header (" + what + ")");
  }
  for (char c : token) {
    if (!std::isdigit(static_cast<unsigned char>(c)) || token.size() > 6) {
      throw ParseError(path + ": bad PGM " + what + " '" + token + "'");
    }
  }
  return std::stoi(token);
}

}  // namespace

OccupancyGrid ReadMapServerMap(const std::string& yaml_path) {
  const KeyValueFile yaml = KeyValueFile::Read(yaml_path);
  const KeyValueEntry& image = yaml.Require("image");
  const double resolution = yaml.ToDouble(yaml.Require("resolution"));
  if (resolution <= 0.0) yaml.Fail(yaml.Require("resolution"), "must be > 0");
  const KeyValueEntry& origin_entry = yaml.Require("origin");
  const std::vector<double> origin = yaml.ToDoubles(origin_entry, 3);
  if (origin[2] != 0.0) {
    yaml.Fail(origin_entry, "a rotated origin (yaw != 0) is not supported");
  }
  const double occupied_thresh = yaml.ToDouble(yaml.Require("occupied_thresh"));
  const double free_thresh = yaml.ToDouble(yaml.Require("free_thresh"));
  const bool negate = yaml.ToInt(yaml.Require("negate")) != 0;
  if (const KeyValueEntry* mode = yaml.Find("mode")) {
    if (mode->value != "trinary")
      yaml.Fail(*mode, "only 'trinary' is supported");
  }
  if (image.value.empty()) yaml.Fail(image, "empty image path");
  const std::string image_path =
      image.value.front() == '/' ? image.value
                                 : DirectoryOf(yaml_path) + "/" + image.value;

  std::ifstream in(image_path, std::ios::binary);
  if (!in) throw ParseError(yaml.Where(image) + ": cannot open " + image_path);
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string data = buffer.str();
  size_t pos = 0;
  std::string magic;
  NextToken(data, &pos, &magic);
  if (magic != "P5" && magic != "P2") {
    throw ParseError(image_path + ": not a PGM image (magic '" + magic + "')");
  }
  const int width = HeaderInt(data, &pos, image_path, "width");
  const int height = HeaderInt(data, &pos, image_path, "height");
  const int maxval = HeaderInt(data, &pos, image_path, "maxval");
  if (width <= 0 || height <= 0 || maxval <= 0 || maxval > 255) {
    throw ParseError(image_path + ": unsupported PGM size or maxval");
  }
  std::vector<int> pixels(static_cast<size_t>(width) * height);
  if (magic == "P5") {
    ++pos;  // the single whitespace after maxval
    if (data.size() < pos + pixels.size()) {
      throw ParseError(image_path + ": truncated PGM pixel data");
    }
    for (size_t i = 0; i < pixels.size(); ++i) {
      pixels[i] = static_cast<unsigned char>(data[pos + i]);
    }
  } else {
    for (size_t i = 0; i < pixels.size(); ++i) {
      pixels[i] = HeaderInt(data, &pos, image_path, "pixel");
    }
  }

  OccupancyGrid grid;
  grid.width = width;
  grid.height = height;
  grid.resolution = resolution;
  grid.origin_x = origin[0];
  grid.origin_y = origin[1];
  grid.cells.resize(pixels.size());
  for (int image_row = 0; image_row < height; ++image_row) {
    const int row = height - 1 - image_row;  // the image stores the top first
    for (int col = 0; col < width; ++col) {
      const double value =
          pixels[static_cast<size_t>(image_row) * width + col] * 255.0 / maxval;
      const double p = negate ? value / 255.0 : (255.0 - value) / 255.0;
      CellState state = CellState::kUnknown;
      if (p > occupied_thresh) {
        state = CellState::kOccupied;
      } else if (p < free_thresh) {
        state = CellState::kFree;
      }
      grid.At(row, col) = state;
    }
  }
  return grid;
}

}  // namespace internal
}  // namespace sim
}  // namespace dynojepp

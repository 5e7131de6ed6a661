// Reading and writing ROS map_server maps: a YAML metadata file plus an image
// (PGM, PNG, anything OpenCV's imgcodecs reads).
//
// The YAML keys are map_server's (ROS 2 Nav2 nav2_map_server/map_io.cpp):
//   image            path of the image, relative to the YAML file's folder
//   resolution       metres per pixel (> 0)
//   origin           [x, y, yaw] of the lower-left pixel's lower-left corner
//   negate           0/1 (or true/false): swap black and white
//   occupied_thresh  pixels with occupancy probability > this are occupied
//   free_thresh      pixels with occupancy probability < this are free
//   mode             trinary (default when absent), scale or raw
// All keys but mode are required, as in map_server. Pixels are converted
// exactly as map_server does:
//   shade = mean of the colour channels / max value (in trinary mode the
//           alpha channel, if any, is averaged in as well);
//   occ   = negate ? shade : 1 - shade;
//   trinary: occ > occupied_thresh -> 100, occ < free_thresh -> 0, else -1;
//   scale:   not fully opaque -> -1, occ > occupied_thresh -> 100,
//            occ < free_thresh -> 0, else rint(100 (occ - free) / (occ - free))
//            with occ - free meaning occupied_thresh - free_thresh;
//   raw:     round(255 shade) if it is in [0, 100], else -1 (negate unused,
//            as in Nav2).
// Image row 0 is the *top* of the map: it becomes grid row height - 1.
// The tri-state OccupancyGrid takes 100 -> occupied, 0 -> free and every other
// value (-1 and the intermediate probabilities of scale/raw maps) -> unknown.
//
// Only origin yaw 0 is supported (every map_server map we know of, SLAM
// Toolbox's included, has it); a non-zero yaw is a ParseError rather than a
// silently misplaced map.
#ifndef DYNOJEPP_MAP_MAP_IO_H_
#define DYNOJEPP_MAP_MAP_IO_H_

#include <cstdint>
#include <string>
#include <vector>

#include "dynojepp/io/key_value_file.h"
#include "dynojepp/map/occupancy_grid.h"

namespace dynojepp {

enum class MapMode { kTrinary, kScale, kRaw };

const char* MapModeName(MapMode mode);

struct MapMetadata {
  std::string image;       // as written in the YAML
  std::string image_path;  // resolved against the YAML's folder
  double resolution = 0.05;
  double origin[3] = {0.0, 0.0, 0.0};
  bool negate = false;
  double occupied_thresh = 0.65;
  double free_thresh = 0.25;
  MapMode mode = MapMode::kTrinary;
};

struct MapServerMap {
  MapMetadata metadata;
  // map_server's nav_msgs/OccupancyGrid values, row 0 at the bottom:
  // -1 unknown, 0..100 occupancy probability in percent.
  std::vector<std::int8_t> occupancy;
  OccupancyGrid grid;
};

// The largest map image LoadMapServerMap accepts, in pixels (width x
// height): 2^26, e.g. 8192 x 8192 = 410 m x 410 m at 5 cm. A map of that
// size takes ~0.4 GB in the grid and its ESDF; a bigger one is an error
// rather than an allocation that may exhaust the machine. PGM/PPM/PAM and
// PNG sizes are read from the file header before anything is decoded, so a
// header that claims 100000 x 100000 allocates nothing; other formats are
// checked after decoding (OpenCV caps those at 2^30 pixels itself).
constexpr std::int64_t kMaxMapImagePixels = std::int64_t{1} << 26;

// The largest |origin x|, |origin y| and resolution of a map YAML (m): a
// finite 1e300 would overflow the map's world coordinates to inf.
constexpr double kMaxMapLength = 1e6;

// Reads the YAML and its image. Throws ParseError naming the file (and line
// and field where there is one) for every malformed input: missing or
// non-numeric keys, NaN/inf, resolution <= 0, thresholds outside
// 0 <= free_thresh < occupied_thresh <= 1, an unknown mode, a missing,
// unreadable or empty image, an image larger than kMaxMapImagePixels, an
// origin or resolution beyond kMaxMapLength.
MapServerMap LoadMapServerMap(const std::string& yaml_path);

// Convenience: LoadMapServerMap(yaml_path).grid.
OccupancyGrid LoadOccupancyGrid(const std::string& yaml_path);

// Applies map_server's pixel conversion to one pixel. channels are the
// colour channels (1 grey or 3 colour) and alpha, in units where max_value is
// white / opaque. As ImageMagick does, the channel mean is taken in those
// (integer) units before dividing by max_value, so a grey value g gives
// exactly shade = g / 255. Exposed for tests.
std::int8_t MapServerPixelValue(const MapMetadata& metadata,
                                const std::vector<double>& channels,
                                double alpha,
                                bool has_alpha,
                                double max_value = 1.0);

// The tri-state cell of a map_server value (see the file comment).
CellState CellStateOfOccupancy(std::int8_t value);

// Writes `grid` as a trinary map_server map: <basename>.pgm (binary P5, free
// 254, occupied 0, unknown 205, top row first, exactly as Nav2's map_saver)
// and <basename>.yaml (image name relative, mode trinary, negate 0,
// occupied_thresh 0.65, free_thresh 0.196). free_thresh is ROS 1 map_saver's
// 0.196, not Nav2's 0.25: unknown pixels (205, occ = 50/255 = 0.19608) would
// read back as free under 0.25. Returns the YAML path. Throws
// std::runtime_error if a file cannot be written or the grid is invalid.
std::string SaveMapServerMap(const OccupancyGrid& grid,
                             const std::string& basename);

}  // namespace dynojepp

#endif  // DYNOJEPP_MAP_MAP_IO_H_

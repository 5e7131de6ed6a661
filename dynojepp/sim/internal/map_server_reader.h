// A minimal ROS map_server reader (YAML + binary/ASCII PGM) so that the
// simulator can load its maps on its own. The project's full loader lives in
// dynojepp/map/; this one will be replaced by it.
#ifndef DYNOJEPP_SIM_INTERNAL_MAP_SERVER_READER_H_
#define DYNOJEPP_SIM_INTERNAL_MAP_SERVER_READER_H_

#include <string>

#include "dynojepp/map/occupancy_grid.h"

namespace dynojepp {
namespace sim {
namespace internal {

// Reads a map_server YAML (image, resolution, origin, negate, occupied_thresh,
// free_thresh; mode trinary or absent) and its PGM image (P5 or P2, maxval
// <= 255, '#' comments). A pixel's occupancy probability is
// p = (255 - value) / 255 (negate: value / 255); p > occupied_thresh is
// occupied, p < free_thresh is free, anything else unknown. Throws ParseError
// naming the file, line and field.
OccupancyGrid ReadMapServerMap(const std::string& yaml_path);

}  // namespace internal
}  // namespace sim
}  // namespace dynojepp

#endif  // DYNOJEPP_SIM_INTERNAL_MAP_SERVER_READER_H_

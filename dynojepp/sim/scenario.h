// Scenario files: one experiment of the paper (Table II) as data. The format
// is the flat "key: value" text of dynojepp/io/key_value_file.h, with one
// indented section per dynamic object; README "Scenario format" lists every
// key. Example:
//
//   name: exp03_head_on
//   map: ../maps/warehouse.yaml      # relative to this file
//   seed: 3
//   max_steps: 400
//   ego_start: 2.5 7.1 0.0           # x y theta (m, m, rad)
//   ego_goal: 21.5 7.1 0.0
//   gps_rate: 1.0
//   object:
//     id: 1
//     behaviour: path                # path | reactive
//     radius: 0.3
//     speed: 0.8
//     start_delay: 0.5
//     waypoints: 21.5 7.1, 12 7.1 2.0, 2.5 7.1   # x y [wait s], ...
//   fault:                           # optional, sim/fault_injection.h
//     kind: sensor_dropout
//     first_frame: 20
//     frames: 10
//
// Every malformed input throws ParseError naming file, line and field:
// missing or duplicated fields, unknown keys, bad numbers, out-of-range
// values (every number at most kMaxScenarioValue = 1e6 in magnitude, in
// SI units; seed, ids and frame counts >= 0), an unknown behaviour, and
// (ValidateScenario) a start or goal outside the map or overlapping an
// obstacle, a waypoint or a path segment that an object of its radius cannot
// occupy.
#ifndef DYNOJEPP_SIM_SCENARIO_H_
#define DYNOJEPP_SIM_SCENARIO_H_

#include <string>
#include <vector>

#include "dynojepp/io/key_value_file.h"
#include "dynojepp/map/occupancy_grid.h"
#include "dynojepp/sim/fault_injection.h"
#include "dynojepp/sim/simulator.h"

namespace dynojepp {
namespace sim {

// The largest magnitude of a number in a scenario file (see above).
constexpr double kMaxScenarioValue = 1e6;

struct Scenario {
  std::string path;  // the scenario file
  std::string name;
  std::string description;
  std::string map_path;  // resolved against the scenario's directory
  SimulatorConfig config;
  // Optional reference route "x y, x y, ..." (ego_route): a hand-drawn
  // collision-free line from start to goal for scripted runs, tests and
  // pictures. The planner computes its own global path; waits are ignored.
  std::vector<Waypoint> ego_route;
  // Source lines, for errors found after parsing.
  int map_line = 0;
  int ego_start_line = 0;
  int ego_goal_line = 0;
  int ego_route_line = 0;
  std::vector<int> object_lines;           // the "object:" header lines
  std::vector<int> object_waypoint_lines;  // their "waypoints:" lines
  // Injected faults ("fault:" sections, sim/fault_injection.h) and their
  // header lines.
  std::vector<FaultSpec> faults;
  std::vector<int> fault_lines;
};

// Parses the text of a scenario file named path (syntax and value ranges).
Scenario ParseScenario(const std::string& text, const std::string& path);
// Reads and parses a scenario file.
Scenario ReadScenario(const std::string& path);
// Geometric checks against the scenario's map (see the file comment).
void ValidateScenario(const Scenario& scenario, const OccupancyGrid& map);
// Reads the scenario, loads its map into *map and validates it.
Scenario LoadScenario(const std::string& path, OccupancyGrid* map);

}  // namespace sim
}  // namespace dynojepp

#endif  // DYNOJEPP_SIM_SCENARIO_H_

// Seeded random scenarios for the safety sweep (issue #9 item 5): on a map,
// a collision-free start and goal joined by a global path of bounded length,
// and 0..max_objects dynamic objects with random behaviours and paths. The
// scenario is a function of (map, seed, options, base configuration) only:
// every random draw comes from one std::mt19937 seeded with the seed (the
// distributions are libstdc++'s, so the same build reproduces it exactly).
//
// Construction (each step retried up to max_attempts times):
//  * start: a uniformly drawn free cell centre whose ESDF clearance is at
//    least ego radius + start_margin; heading along the global path's first
//    metre plus U(-heading_jitter, heading_jitter);
//  * goal: another such point; the global path (planning/global_planner.h,
//    the planner the robot uses, robot radius = ego radius) must exist and
//    have a length in [min_path_length, max_path_length], and every point of
//    it (resampled every 0.1 m) must lie on a known-free cell;
//  * objects (count uniform in [0, max_objects]), each one of
//      kHeadOn    drives the ego's global path backwards from a random point
//                 in its second half (path behaviour);
//      kCrossing  follows a global path between two random free points
//                 within crossing_radius of a random point of the ego's path;
//      kStanding  stands still on a free point within standing_offset of the
//                 ego's path (a speed-0 object);
//      kReactive  a crossing path with the reactive (ego-avoiding) behaviour;
//    radius, speed and start delay uniform in their ranges; an object must
//    start clear of the ego start and of the other objects (0.2 m) and
//    never stand on the goal, and every
//    waypoint and segment must pass ValidateScenario (sim/scenario.h).
//  * max_steps = ceil(path length / nominal_speed / dt) + extra_steps,
//    capped at step_cap.
#ifndef DYNOJEPP_EVAL_RANDOM_SCENARIOS_H_
#define DYNOJEPP_EVAL_RANDOM_SCENARIOS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "dynojepp/map/esdf.h"
#include "dynojepp/map/occupancy_grid.h"
#include "dynojepp/sim/scenario.h"

namespace dynojepp {

enum class RandomObjectKind { kHeadOn, kCrossing, kStanding, kReactive };
std::string RandomObjectKindName(RandomObjectKind kind);

struct RandomScenarioOptions {
  double min_path_length = 3.0;  // m
  double max_path_length = 8.0;  // m
  int max_objects = 3;
  double start_margin = 0.2;    // m beyond the ego radius
  double heading_jitter = 0.5;  // rad
  double object_radius_min = 0.2;
  double object_radius_max = 0.3;  // <= ego radius keeps head-on paths valid
  double object_speed_min = 0.3;   // m/s
  double object_speed_max = 0.8;
  double object_delay_max = 2.0;  // s
  double crossing_radius = 3.0;   // m
  double standing_offset = 1.2;   // m
  double nominal_speed = 0.5;     // m/s, for max_steps
  int extra_steps = 30;
  int step_cap = 400;
  int max_attempts = 500;
};

struct RandomScenario {
  sim::Scenario scenario;  // name "random_<map stem>_<seed>", path empty
  std::vector<Eigen::Vector2d> global_path;
  double global_path_length = 0.0;
  std::vector<RandomObjectKind> object_kinds;  // one per object
};

// Generates the scenario for (map, seed). `base` supplies everything the
// generator does not draw (sensors, noise, dt, ego limits); its seed is
// replaced by `seed`, its start, goal and objects by random ones. The map
// and esdf must be the same map (map_path is recorded in the scenario).
// False with *error if no valid scenario was found within max_attempts.
bool GenerateRandomScenario(const OccupancyGrid& map,
                            const Esdf& esdf,
                            const std::string& map_path,
                            std::uint32_t seed,
                            const sim::SimulatorConfig& base,
                            const RandomScenarioOptions& options,
                            RandomScenario* out,
                            std::string* error);

// The scenario as a scenario file (sim/scenario.h format) that
// ParseScenario reads back to the same configuration (map path as given).
std::string ScenarioFileText(const sim::Scenario& scenario);

}  // namespace dynojepp

#endif  // DYNOJEPP_EVAL_RANDOM_SCENARIOS_H_

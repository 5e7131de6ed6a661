// One evaluated closed-loop run: a scenario (file or name), a controller
// configuration, a repetition seed and an optional map override, run with
// eval/run_record.h and summarised with eval/run_summary.h. Runs share no
// state: the result depends only on (scenario, config, weight, seed).
#ifndef DYNOJEPP_EVAL_RUN_SCENARIO_H_
#define DYNOJEPP_EVAL_RUN_SCENARIO_H_

#include <string>

#include "dynojepp/eval/run_record.h"
#include "dynojepp/eval/run_summary.h"
#include "dynojepp/map/occupancy_grid.h"
#include "dynojepp/sim/scenario.h"

namespace dynojepp {

struct RunSpec {
  // A scenario file, or a name looked up as <scenario_dir>/<name>.yaml.
  std::string scenario;
  std::string scenario_dir = "data/scenarios";
  std::string config = "directed";  // sim::ControllerNames()
  double cooperation_weight = 0.0;
  // Repetition r runs with the simulator seed (scenario seed + r): the noise
  // changes, the scenario does not.
  int repetition = 0;
  // Any map_server YAML replacing the scenario's map (the scenario's poses
  // are validated against it).
  std::string map_override;
  RecordOptions record;
  // If set, the run's measurements and ground truth are saved into this
  // directory as a measurement dataset (io/measurement_dataset.h).
  std::string record_dir;
};

struct RunOutput {
  sim::Scenario scenario;
  OccupancyGrid map;
  RunRecord record;
  RunSummary summary;
};

// The scenario file for a name or path: an existing file as is, else
// <dir>/<name>.yaml (or <dir>/<name> if it already ends in .yaml). Empty if
// none exists.
std::string ResolveScenarioPath(const std::string& name_or_path,
                                const std::string& dir);

// Runs the spec. False with a message (scenario or map parse error, unknown
// config) in *error.
bool RunScenario(const RunSpec& spec, RunOutput* output, std::string* error);

}  // namespace dynojepp

#endif  // DYNOJEPP_EVAL_RUN_SCENARIO_H_

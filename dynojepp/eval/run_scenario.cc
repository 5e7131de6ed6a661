#include "dynojepp/eval/run_scenario.h"

#include <exception>
#include <fstream>
#include <memory>

#include "dynojepp/io/dataset_recorder.h"
#include "dynojepp/io/key_value_file.h"
#include "dynojepp/map/map_io.h"
#include "dynojepp/sim/run_controllers.h"
#include "dynojepp/sim/simulator.h"

namespace dynojepp {

namespace {

bool FileExists(const std::string& path) {
  std::ifstream f(path);
  return static_cast<bool>(f);
}

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

std::string ResolveScenarioPath(const std::string& name_or_path,
                                const std::string& dir) {
  if (name_or_path.empty()) return "";
  if (FileExists(name_or_path)) return name_or_path;
  const std::string base =
      dir.empty() ? name_or_path : dir + "/" + name_or_path;
  const std::string candidate = EndsWith(base, ".yaml") ? base : base + ".yaml";
  return FileExists(candidate) ? candidate : "";
}

bool RunScenario(const RunSpec& spec, RunOutput* out, std::string* error) {
  const std::string path =
      ResolveScenarioPath(spec.scenario, spec.scenario_dir);
  if (path.empty()) {
    *error = "scenario '" + spec.scenario +
             "' is neither a file nor a name in " + spec.scenario_dir;
    return false;
  }
  if (spec.repetition < 0) {
    *error = "repetition must be >= 0";
    return false;
  }
  try {
    if (spec.map_override.empty()) {
      out->scenario = sim::LoadScenario(path, &out->map);
    } else {
      out->scenario = sim::ReadScenario(path);
      out->map = LoadOccupancyGrid(spec.map_override);
      out->scenario.map_path = spec.map_override;
      sim::ValidateScenario(out->scenario, out->map);
    }
  } catch (const ParseError& e) {
    *error = e.what();
    return false;
  }
  sim::SimulatorConfig config = out->scenario.config;
  config.seed =
      out->scenario.config.seed + static_cast<unsigned>(spec.repetition);
  sim::Simulator simulator(config, out->map);
  std::unique_ptr<sim::ReportingController> controller = sim::MakeController(
      spec.config, &simulator, out->scenario, spec.cooperation_weight, error);
  if (!controller) return false;
  RecordOptions record_options = spec.record;
  std::unique_ptr<DatasetRecorder> recorder;
  if (!spec.record_dir.empty()) {
    recorder = std::make_unique<DatasetRecorder>(
        &simulator, nullptr, RecorderOptionsFor(out->scenario));
    // on_step runs after Compute and before the simulator steps, so
    // simulator.frame() is the frame the controller just saw.
    record_options.on_step = [&simulator,
                              rec = recorder.get(),
                              next = spec.record.on_step](
                                 const RunRecord& r,
                                 const sim::StepTelemetry& t) {
      rec->Record(simulator.frame());
      if (next) next(r, t);
    };
  }
  out->record = RecordEpisode(&simulator, controller.get(), record_options);
  if (recorder) {
    try {
      recorder->Save(spec.record_dir);
    } catch (const std::exception& e) {
      *error = e.what();
      return false;
    }
  }
  out->summary =
      SummarizeRun(out->record,
                   out->scenario.name.empty() ? path : out->scenario.name,
                   spec.config,
                   spec.cooperation_weight,
                   config.seed);
  return true;
}

}  // namespace dynojepp

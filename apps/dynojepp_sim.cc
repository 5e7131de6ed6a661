// One closed-loop run: a scenario (file or name in data/scenarios/), a
// configuration, an optional map override. Prints the summary and writes the
// summary JSON, a picture of the run, TUM trajectories, the per-step CSV log
// and optionally per-step frames. All logic is in dynojepp/eval/.
#include <cstdio>
#include <string>
#include <vector>

#include "dynojepp/eval/run_outputs.h"
#include "dynojepp/eval/run_scenario.h"
#include "dynojepp/map/map_io.h"
#include "gflags/gflags.h"

#ifndef DYNOJEPP_DATA_DIR
#define DYNOJEPP_DATA_DIR "data"
#endif

DEFINE_string(scenario,
              "exp03_head_on",
              "scenario file or name in --scenario_dir");
DEFINE_string(scenario_dir,
              DYNOJEPP_DATA_DIR "/scenarios",
              "where scenario names are looked up");
DEFINE_string(config,
              "directed",
              "controller: undirected, directed, decoupled, cooperative "
              "(DynoJEPP) or route (blind route follower + estimator)");
DEFINE_double(weight, 0.1, "cooperation weight (config cooperative)");
DEFINE_int32(repetition, 0, "repetition r: simulator seed = scenario seed + r");
DEFINE_string(map, "", "map_server YAML replacing the scenario's map");
DEFINE_string(record,
              "",
              "also save the run as a measurement dataset in this directory "
              "(replay it with dynojepp_replay)");
DEFINE_string(out_dir, "out", "where the default output files go");
DEFINE_string(
    summary,
    "",
    "summary JSON (default <out_dir>/<scenario>_<config>_summary.json)");
DEFINE_string(figure,
              "",
              "PNG of the run (default <out_dir>/<scenario>_<config>.png)");
DEFINE_string(
    csv,
    "",
    "per-step CSV log (default <out_dir>/<scenario>_<config>_steps.csv)");
DEFINE_string(tum_dir,
              "",
              "TUM trajectories (default <out_dir>/<scenario>_<config>_tum)");
DEFINE_string(frames_dir,
              "",
              "if set, a PNG per --frame_every steps goes here");
DEFINE_int32(frame_every, 1, "frame interval (steps)");
DEFINE_int32(width, 1400, "picture width (pixels)");

int main(int argc, char** argv) {
  gflags::SetUsageMessage("closed-loop run of one scenario");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  using namespace dynojepp;

  RunSpec spec;
  spec.scenario = FLAGS_scenario;
  spec.scenario_dir = FLAGS_scenario_dir;
  spec.config = FLAGS_config;
  spec.cooperation_weight = FLAGS_config == "cooperative" ? FLAGS_weight : 0.0;
  spec.repetition = FLAGS_repetition;
  spec.map_override = FLAGS_map;
  spec.record_dir = FLAGS_record;
  std::string error;

  // Frames need the map and the scenario's view before the run: load them
  // once up front (RunScenario loads them again; cheap).
  RunOutput preview;
  int frame_failures = 0;
  if (!FLAGS_frames_dir.empty()) {
    if (!MakeDirectories(FLAGS_frames_dir, &error)) {
      std::fprintf(stderr, "%s\n", error.c_str());
      return 1;
    }
    const std::string path =
        ResolveScenarioPath(spec.scenario, spec.scenario_dir);
    try {
      if (path.empty())
        throw ParseError("scenario '" + spec.scenario + "' not found");
      preview.scenario = sim::ReadScenario(path);
      preview.map = LoadOccupancyGrid(spec.map_override.empty()
                                          ? preview.scenario.map_path
                                          : spec.map_override);
    } catch (const ParseError& e) {
      std::fprintf(stderr, "%s\n", e.what());
      return 1;
    }
    RunFigureOptions frame_options;
    frame_options.width = FLAGS_width;
    frame_options.title = preview.scenario.name + " - " + spec.config;
    ScenarioView(preview.scenario, preview.map, 1.5, &frame_options);
    spec.record.on_step = FrameWriter(&preview.map,
                                      FLAGS_frames_dir,
                                      FLAGS_frame_every,
                                      frame_options,
                                      &frame_failures);
  }

  RunOutput run;
  if (!RunScenario(spec, &run, &error)) {
    std::fprintf(stderr, "%s\n", error.c_str());
    return 1;
  }
  std::printf("%s", FormatRunSummary(run.summary).c_str());

  const std::string stem =
      FLAGS_out_dir + "/" + run.summary.scenario + "_" + spec.config +
      (FLAGS_repetition > 0 ? "_r" + std::to_string(FLAGS_repetition) : "");
  RunOutputPaths paths;
  paths.summary_json =
      FLAGS_summary.empty() ? stem + "_summary.json" : FLAGS_summary;
  paths.figure_png = FLAGS_figure.empty() ? stem + ".png" : FLAGS_figure;
  paths.step_csv = FLAGS_csv.empty() ? stem + "_steps.csv" : FLAGS_csv;
  paths.tum_dir = FLAGS_tum_dir.empty() ? stem + "_tum" : FLAGS_tum_dir;
  std::vector<std::string> written;
  if (!WriteRunOutputs(run,
                       paths,
                       FigureOptionsFor(run.summary, FLAGS_width),
                       &written,
                       &error)) {
    std::fprintf(stderr, "%s\n", error.c_str());
    return 1;
  }
  std::printf("wrote %s, %s, %s and %zu TUM files in %s\n",
              paths.summary_json.c_str(),
              paths.figure_png.c_str(),
              paths.step_csv.c_str(),
              written.size() - 3,
              paths.tum_dir.c_str());
  if (!FLAGS_frames_dir.empty()) {
    std::printf("frames in %s (%d write failures)\n",
                FLAGS_frames_dir.c_str(),
                frame_failures);
  }
  return frame_failures == 0 ? 0 : 1;
}

// Files of one evaluated run (dynojepp_sim): the summary JSON, the figure
// PNG (viz/run_figure.h), TUM trajectories (estimate and ground truth, ego
// and every object) and the per-step CSV log; and a frame writer that draws
// every n-th step while the run goes.
#ifndef DYNOJEPP_EVAL_RUN_OUTPUTS_H_
#define DYNOJEPP_EVAL_RUN_OUTPUTS_H_

#include <functional>
#include <string>
#include <vector>

#include "dynojepp/eval/run_scenario.h"
#include "dynojepp/viz/run_figure.h"

namespace dynojepp {

struct RunOutputPaths {
  std::string summary_json;  // empty: not written
  std::string figure_png;
  std::string step_csv;
  // Directory for ego_estimate.tum, ego_ground_truth.tum,
  // object_<id>_estimate.tum, object_<id>_ground_truth.tum.
  std::string tum_dir;
};

// Writes what is named; returns the paths written, false with *error at the
// first failure.
bool WriteRunOutputs(const RunOutput& run,
                     const RunOutputPaths& paths,
                     const RunFigureOptions& figure,
                     std::vector<std::string>* written,
                     std::string* error);

// The figure title/subtitle for a run.
RunFigureOptions FigureOptionsFor(const RunSummary& summary, int width);

// The box around a scenario's start, goal, route and object waypoints, grown
// by `margin` metres and clipped to the map (a fixed view for frames).
void ScenarioView(const sim::Scenario& scenario,
                  const OccupancyGrid& map,
                  double margin,
                  RunFigureOptions* figure);

// An on_step callback writing <dir>/frame_<k, 5 digits>.png every `every`
// steps. The map must outlive the callback. Write errors are counted in
// *failures (if non-null).
std::function<void(const RunRecord&, const sim::StepTelemetry&)> FrameWriter(
    const OccupancyGrid* map,
    const std::string& dir,
    int every,
    const RunFigureOptions& figure,
    int* failures);

// Creates a directory and its parents; false with *error on failure.
bool MakeDirectories(const std::string& dir, std::string* error);

}  // namespace dynojepp

#endif  // DYNOJEPP_EVAL_RUN_OUTPUTS_H_

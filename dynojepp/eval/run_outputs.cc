#include "dynojepp/eval/run_outputs.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "dynojepp/io/json_writer.h"
#include "dynojepp/io/tum_writer.h"
#include "dynojepp/viz/canvas.h"

namespace dynojepp {

bool MakeDirectories(const std::string& dir, std::string* error) {
  if (dir.empty()) return true;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    *error = dir + ": cannot create directory: " + ec.message();
    return false;
  }
  return true;
}

RunFigureOptions FigureOptionsFor(const RunSummary& s, int width) {
  RunFigureOptions o;
  o.width = width;
  char weight[64];
  std::snprintf(weight, sizeof(weight), " (w = %g)", s.cooperation_weight);
  o.title = s.scenario + " - " + s.config +
            (s.config == "cooperative" ? std::string(weight) : "");
  char buf[256];
  std::snprintf(buf,
                sizeof(buf),
                "%s after %d steps, seed %u, min object gap %.2f m",
                s.status.c_str(),
                s.steps,
                s.seed,
                s.min_object_clearance);
  o.subtitle = buf;
  return o;
}

bool WriteRunOutputs(const RunOutput& run,
                     const RunOutputPaths& paths,
                     const RunFigureOptions& figure,
                     std::vector<std::string>* written,
                     std::string* error) {
  const auto parent = [](const std::string& path) {
    return std::filesystem::path(path).parent_path().string();
  };
  if (!paths.summary_json.empty()) {
    if (!MakeDirectories(parent(paths.summary_json), error) ||
        !WriteJsonFile(
            paths.summary_json, RunSummaryToJson(run.summary), error)) {
      return false;
    }
    written->push_back(paths.summary_json);
  }
  if (!paths.figure_png.empty()) {
    const cv::Mat image =
        DrawRunFigure(run.map, run.record, run.record.last, figure);
    if (!MakeDirectories(parent(paths.figure_png), error) ||
        !WritePng(paths.figure_png, image, error)) {
      return false;
    }
    written->push_back(paths.figure_png);
  }
  if (!paths.step_csv.empty()) {
    if (!MakeDirectories(parent(paths.step_csv), error) ||
        !WriteStepLogCsv(paths.step_csv, run.record, error)) {
      return false;
    }
    written->push_back(paths.step_csv);
  }
  if (!paths.tum_dir.empty()) {
    if (!MakeDirectories(paths.tum_dir, error)) return false;
    const double dt = run.record.dt;
    const auto write = [&](const std::string& name,
                           const std::map<int64_t, SE3d>& trajectory) {
      const std::string path = paths.tum_dir + "/" + name;
      if (!WriteTumFile(path, trajectory, dt, error)) return false;
      written->push_back(path);
      return true;
    };
    if (!write("ego_estimate.tum", run.record.last.ego_trajectory) ||
        !write("ego_ground_truth.tum",
               GroundTruthEgoTrajectory(run.record.ground_truth))) {
      return false;
    }
    for (const auto& [id, trajectory] : run.record.last.object_trajectories) {
      if (!write("object_" + std::to_string(id) + "_estimate.tum",
                 trajectory)) {
        return false;
      }
    }
    for (const auto& [id, trajectory] :
         GroundTruthObjectPoses(run.record.ground_truth)) {
      if (!write("object_" + std::to_string(id) + "_ground_truth.tum",
                 trajectory)) {
        return false;
      }
    }
  }
  return true;
}

void ScenarioView(const sim::Scenario& scenario,
                  const OccupancyGrid& map,
                  double margin,
                  RunFigureOptions* figure) {
  Eigen::Vector2d lo(scenario.config.ego_start.x, scenario.config.ego_start.y);
  Eigen::Vector2d hi = lo;
  const auto add = [&](double x, double y) {
    lo = lo.cwiseMin(Eigen::Vector2d(x, y));
    hi = hi.cwiseMax(Eigen::Vector2d(x, y));
  };
  add(scenario.config.ego_goal.x, scenario.config.ego_goal.y);
  for (const sim::Waypoint& w : scenario.ego_route) add(w.x, w.y);
  for (const sim::ObjectSpec& o : scenario.config.objects) {
    for (const sim::Waypoint& w : o.waypoints) add(w.x, w.y);
  }
  const Eigen::Vector2d map_lo(map.origin_x, map.origin_y);
  const Eigen::Vector2d map_hi(map.origin_x + map.width * map.resolution,
                               map.origin_y + map.height * map.resolution);
  figure->fixed_view = true;
  figure->view_min = (lo - Eigen::Vector2d::Constant(margin)).cwiseMax(map_lo);
  figure->view_max = (hi + Eigen::Vector2d::Constant(margin)).cwiseMin(map_hi);
}

std::function<void(const RunRecord&, const sim::StepTelemetry&)> FrameWriter(
    const OccupancyGrid* map,
    const std::string& dir,
    int every,
    const RunFigureOptions& figure,
    int* failures) {
  return [=](const RunRecord& record, const sim::StepTelemetry& telemetry) {
    const int k = record.steps.back().k;
    if (every <= 0 || k % every != 0) return;
    RunFigureOptions o = figure;
    o.subtitle = "step " + std::to_string(k);
    char name[64];
    std::snprintf(name, sizeof(name), "/frame_%05d.png", k);
    std::string error;
    if (!WritePng(
            dir + name, DrawRunFigure(*map, record, telemetry, o), &error) &&
        failures != nullptr) {
      ++*failures;
    }
  };
}

}  // namespace dynojepp

// Pictures of closed-loop runs in the colours of the paper's Fig. 6: ego
// robot black box, ego estimation green, ego local plan orange, global plan
// pink, local goal arrow, dynamic object red box, object estimation light
// blue, object prediction dark blue, ground-truth object path black (the
// ego's ground-truth path is drawn dashed grey). The map's occupied cells are
// dark grey, unknown cells light grey. A legend strip sits below the plot.
#ifndef DYNOJEPP_VIZ_RUN_FIGURE_H_
#define DYNOJEPP_VIZ_RUN_FIGURE_H_

#include <string>

#include "Eigen/Core"
#include "dynojepp/eval/run_record.h"
#include "dynojepp/map/occupancy_grid.h"
#include "dynojepp/sim/run_telemetry.h"
#include "opencv2/core.hpp"

namespace dynojepp {

namespace run_colors {
const cv::Scalar kEgoRobot(0, 0, 0);
const cv::Scalar kEgoEstimation(40, 170, 40);       // green
const cv::Scalar kEgoPlan(0, 140, 255);             // orange
const cv::Scalar kGlobalPlan(180, 105, 255);        // pink
const cv::Scalar kLocalGoal(130, 0, 130);           // purple arrow
const cv::Scalar kDynamicObject(30, 30, 220);       // red
const cv::Scalar kObjectEstimation(240, 200, 120);  // light blue
const cv::Scalar kObjectPrediction(140, 30, 0);     // dark blue
const cv::Scalar kGroundTruth(0, 0, 0);             // black
const cv::Scalar kEgoGroundTruth(150, 150, 150);    // grey, dashed
const cv::Scalar kOccupied(95, 95, 95);
const cv::Scalar kUnknown(215, 215, 215);
}  // namespace run_colors

struct RunFigureOptions {
  int width = 1400;  // pixels; the height follows the shown area's aspect
  // Show only the area the run used (trajectories, paths, objects) plus
  // `margin` metres, instead of the whole map.
  bool crop = true;
  double margin = 1.5;
  // If set, show exactly this world box instead (e.g. the same view for
  // every frame of a run).
  bool fixed_view = false;
  Eigen::Vector2d view_min = Eigen::Vector2d::Zero();
  Eigen::Vector2d view_max = Eigen::Vector2d::Zero();
  std::string title;
  std::string subtitle;
};

// The state at record.steps.back() (its plan, predictions and goal from
// `telemetry`), with the trajectories up to that step.
cv::Mat DrawRunFigure(const OccupancyGrid& map,
                      const RunRecord& record,
                      const sim::StepTelemetry& telemetry,
                      const RunFigureOptions& options);

}  // namespace dynojepp

#endif  // DYNOJEPP_VIZ_RUN_FIGURE_H_

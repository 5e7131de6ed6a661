#include "dynojepp/viz/run_figure.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "dynojepp/geometry/se2.h"
#include "dynojepp/viz/canvas.h"
#include "opencv2/imgproc.hpp"

namespace dynojepp {

namespace {

using Eigen::Vector2d;

struct Box {
  Vector2d min = Vector2d::Constant(1e300);
  Vector2d max = Vector2d::Constant(-1e300);
  void Add(const Vector2d& p) {
    if (!p.allFinite()) return;
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  bool valid() const { return min.x() <= max.x() && min.y() <= max.y(); }
};

Vector2d Xy(const SE3d& T) { return T.translation().head<2>(); }

// A square of half-size r centred at (x, y) rotated by theta, in pixels.
std::vector<cv::Point> BoxPixels(
    const Canvas& canvas, double x, double y, double theta, double r) {
  const double c = std::cos(theta), s = std::sin(theta);
  std::vector<cv::Point> corners;
  for (const auto& [u, v] :
       {std::pair<double, double>{r, r}, {-r, r}, {-r, -r}, {r, -r}}) {
    const Vector2d p(x + c * u - s * v, y + s * u + c * v);
    const cv::Point2d q = canvas.ToPixel(p);
    corners.emplace_back(cvRound(q.x), cvRound(q.y));
  }
  return corners;
}

void DrawBox(cv::Mat& image,
             const Canvas& canvas,
             double x,
             double y,
             double theta,
             double r,
             const cv::Scalar& color,
             bool filled,
             int thickness = 2) {
  const std::vector<cv::Point> corners = BoxPixels(canvas, x, y, theta, r);
  if (filled) {
    cv::fillConvexPoly(image, corners, color, cv::LINE_AA);
  } else {
    cv::polylines(image, corners, true, color, thickness, cv::LINE_AA);
  }
  // Heading tick from the centre to the front edge.
  const cv::Point2d c = canvas.ToPixel(Vector2d(x, y));
  const cv::Point2d f = canvas.ToPixel(
      Vector2d(x + r * std::cos(theta), y + r * std::sin(theta)));
  cv::line(image,
           c,
           f,
           filled ? cv::Scalar(255, 255, 255) : color,
           std::max(1, thickness - 1),
           cv::LINE_AA);
}

void DrawMap(const OccupancyGrid& map, Canvas* canvas) {
  cv::Mat image = canvas->image();  // shares the canvas' pixels
  const Vector2d lo = canvas->world_min(), hi = canvas->world_max();
  const int r0 = std::max(0, map.CellRow(lo.y()));
  const int r1 = std::min(map.height - 1, map.CellRow(hi.y()));
  const int c0 = std::max(0, map.CellCol(lo.x()));
  const int c1 = std::min(map.width - 1, map.CellCol(hi.x()));
  const cv::Point2d p_lo = canvas->ToPixel(lo), p_hi = canvas->ToPixel(hi);
  const cv::Rect plot(cv::Point(cvRound(p_lo.x), cvRound(p_hi.y)),
                      cv::Point(cvRound(p_hi.x), cvRound(p_lo.y)));
  cv::Mat roi = image(plot & cv::Rect(0, 0, image.cols, image.rows));
  const cv::Point offset = (plot & cv::Rect(0, 0, image.cols, image.rows)).tl();
  for (int row = r0; row <= r1; ++row) {
    int col = c0;
    while (col <= c1) {
      const CellState state = map.At(row, col);
      int end = col;
      while (end + 1 <= c1 && map.At(row, end + 1) == state) ++end;
      if (state != CellState::kFree) {
        const cv::Point2d a = canvas->ToPixel(
            Vector2d(map.origin_x + col * map.resolution,
                     map.origin_y + (row + 1) * map.resolution));
        const cv::Point2d b =
            canvas->ToPixel(Vector2d(map.origin_x + (end + 1) * map.resolution,
                                     map.origin_y + row * map.resolution));
        cv::rectangle(roi,
                      cv::Point(cvFloor(a.x), cvFloor(a.y)) - offset,
                      cv::Point(cvCeil(b.x) - 1, cvCeil(b.y) - 1) - offset,
                      state == CellState::kOccupied ? run_colors::kOccupied
                                                    : run_colors::kUnknown,
                      cv::FILLED);
      }
      col = end + 1;
    }
  }
}

}  // namespace

cv::Mat DrawRunFigure(const OccupancyGrid& map,
                      const RunRecord& record,
                      const sim::StepTelemetry& t,
                      const RunFigureOptions& options) {
  const int k = record.steps.empty() ? 0 : record.steps.back().k;
  // Ground truth up to frame k; a finished run also shows its last frame
  // (where it reached the goal or collided).
  const bool finished = record.episode.status != sim::EpisodeStatus::kRunning;
  std::vector<const sim::GroundTruthFrame*> gt;
  for (const sim::GroundTruthFrame& f : record.ground_truth) {
    if (finished || f.k <= k) gt.push_back(&f);
  }

  Box box;
  const Vector2d map_lo(map.origin_x, map.origin_y);
  const Vector2d map_hi(map.origin_x + map.width * map.resolution,
                        map.origin_y + map.height * map.resolution);
  if (options.crop && !options.fixed_view) {
    for (const auto* f : gt) {
      box.Add(Vector2d(f->ego_pose.x, f->ego_pose.y));
      for (const auto& o : f->objects) box.Add(Vector2d(o.pose.x, o.pose.y));
    }
    for (const auto& p : t.global_path) box.Add(p);
    for (const auto& p : t.ego_plan) box.Add(p.head<2>());
    for (const auto& [id, pred] : t.predictions) {
      for (const auto& p : pred) box.Add(p);
    }
  }
  Vector2d lo = map_lo, hi = map_hi;
  if (options.fixed_view) {
    lo = options.view_min;
    hi = options.view_max;
  } else if (box.valid()) {
    lo = (box.min - Vector2d::Constant(options.margin)).cwiseMax(map_lo);
    hi = (box.max + Vector2d::Constant(options.margin)).cwiseMin(map_hi);
    // At least 4 m on each axis, so that a short run still shows context.
    for (int i = 0; i < 2; ++i) {
      if (hi[i] - lo[i] < 4.0) {
        const double c = 0.5 * (lo[i] + hi[i]);
        lo[i] = c - 2.0;
        hi[i] = c + 2.0;
      }
    }
  }
  const Canvas::Margins margins;
  const int plot_w =
      std::max(100, options.width - margins.left - margins.right);
  const double aspect = (hi.y() - lo.y()) / std::max(1e-6, hi.x() - lo.x());
  const int plot_h = std::clamp(
      static_cast<int>(std::lround(plot_w * aspect)), 150, 3 * plot_w);
  Canvas canvas(
      options.width, plot_h + margins.top + margins.bottom, lo, hi, margins);
  const double span = std::max(hi.x() - lo.x(), hi.y() - lo.y());
  canvas.DrawAxes(span > 30 ? 5.0 : (span > 12 ? 2.0 : 1.0));
  DrawMap(map, &canvas);
  canvas.DrawTitle(options.title, options.subtitle);
  cv::Mat image = canvas.image();

  // Global plan, wide so that paths drawn over it leave it visible.
  if (t.global_path.size() >= 2) {
    canvas.DrawPolyline(t.global_path, run_colors::kGlobalPlan, 7);
  }
  // Ground-truth paths: objects black, ego dashed grey.
  std::map<int, std::vector<Vector2d>> object_paths;
  std::vector<Vector2d> ego_path;
  for (const auto* f : gt) {
    ego_path.emplace_back(f->ego_pose.x, f->ego_pose.y);
    for (const auto& o : f->objects) {
      object_paths[o.object_id].emplace_back(o.pose.x, o.pose.y);
    }
  }
  for (const auto& [id, path] : object_paths) {
    canvas.DrawPolyline(path, run_colors::kGroundTruth, 2);
  }
  canvas.DrawPolyline(ego_path, run_colors::kEgoGroundTruth, 2, true);
  // Object estimation (trajectories estimated so far and the current pose).
  for (const auto& [id, trajectory] : t.object_trajectories) {
    std::vector<Vector2d> points;
    for (const auto& [j, L] : trajectory) {
      if (j <= k) points.push_back(Xy(L));
    }
    canvas.DrawPolyline(points, run_colors::kObjectEstimation, 3);
  }
  // Ego estimation: the online estimates.
  std::vector<Vector2d> ego_est;
  for (const StepRecord& s : record.steps) {
    if (s.T_world_body_est) ego_est.push_back(Xy(*s.T_world_body_est));
  }
  canvas.DrawPolyline(ego_est, run_colors::kEgoEstimation, 3);
  // Predictions.
  for (const auto& [id, pred] : t.predictions) {
    canvas.DrawPolyline(pred, run_colors::kObjectPrediction, 3);
    for (const auto& p : pred) {
      canvas.DrawDisc(p, 0.035, run_colors::kObjectPrediction);
    }
  }
  // Ego local plan.
  if (!t.ego_plan.empty()) {
    std::vector<Vector2d> plan;
    if (!ego_est.empty()) plan.push_back(ego_est.back());
    for (const auto& p : t.ego_plan) plan.push_back(p.head<2>());
    canvas.DrawPolyline(plan, run_colors::kEgoPlan, 3);
    for (const auto& p : t.ego_plan) {
      canvas.DrawDisc(p.head<2>(), 0.035, run_colors::kEgoPlan);
    }
  }
  // Local goal arrow.
  if (t.local_goal) {
    const Vector2d g = t.local_goal->head<2>();
    const double len = 0.8;
    const Vector2d tip = g + len * Vector2d(std::cos(t.local_goal->z()),
                                            std::sin(t.local_goal->z()));
    cv::arrowedLine(image,
                    canvas.ToPixel(g),
                    canvas.ToPixel(tip),
                    run_colors::kLocalGoal,
                    3,
                    cv::LINE_AA,
                    0,
                    0.35);
  }
  // Bodies at frame k: objects red boxes, their estimates light blue
  // outlines; the ego black box.
  if (!gt.empty()) {
    const sim::GroundTruthFrame& f = *gt.back();
    for (const auto& o : f.objects) {
      auto r = record.object_radii.find(o.object_id);
      const double radius = r == record.object_radii.end() ? 0.3 : r->second;
      DrawBox(image,
              canvas,
              o.pose.x,
              o.pose.y,
              o.pose.theta,
              radius,
              run_colors::kDynamicObject,
              true);
      canvas.DrawText(Vector2d(o.pose.x, o.pose.y + radius),
                      std::to_string(o.object_id),
                      run_colors::kDynamicObject);
    }
    for (const auto& [id, L] : t.object_poses) {
      auto r = record.object_radii.find(static_cast<int>(id));
      const double radius = r == record.object_radii.end() ? 0.3 : r->second;
      const Eigen::Vector3d p = ToPlanar(L);
      DrawBox(image,
              canvas,
              p.x(),
              p.y(),
              p.z(),
              radius,
              run_colors::kObjectEstimation,
              false);
    }
    DrawBox(image,
            canvas,
            f.ego_pose.x,
            f.ego_pose.y,
            f.ego_pose.theta,
            record.ego_radius,
            run_colors::kEgoRobot,
            true);
  }

  std::vector<LegendEntry> legend = {
      {"ego robot", run_colors::kEgoRobot, LegendEntry::Kind::kPatch},
      {"ego estimation", run_colors::kEgoEstimation},
      {"ego ground truth",
       run_colors::kEgoGroundTruth,
       LegendEntry::Kind::kDashedLine},
      {"ego local plan", run_colors::kEgoPlan},
      {"global plan", run_colors::kGlobalPlan},
      {"local goal (arrow)", run_colors::kLocalGoal},
      {"dynamic object", run_colors::kDynamicObject, LegendEntry::Kind::kPatch},
      {"object estimation", run_colors::kObjectEstimation},
      {"object prediction", run_colors::kObjectPrediction},
      {"ground-truth object path", run_colors::kGroundTruth},
  };
  return Stacked({canvas.image(), LegendStrip(options.width, legend)});
}

}  // namespace dynojepp

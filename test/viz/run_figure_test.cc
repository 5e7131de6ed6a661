#include "dynojepp/viz/run_figure.h"

#include <cstdio>
#include <string>

#include "dynojepp/viz/canvas.h"
#include "gtest/gtest.h"
#include "opencv2/imgcodecs.hpp"

namespace dynojepp {
namespace {

SE3d At(double x, double y) {
  return SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(x, y, 0));
}

int CountColor(const cv::Mat& image, const cv::Scalar& c) {
  int n = 0;
  for (int r = 0; r < image.rows; ++r) {
    for (int col = 0; col < image.cols; ++col) {
      const cv::Vec3b p = image.at<cv::Vec3b>(r, col);
      if (p[0] == c[0] && p[1] == c[1] && p[2] == c[2]) ++n;
    }
  }
  return n;
}

// A 10 m x 6 m map with a wall, an ego driving along x and an object coming
// the other way: every element of the figure is present.
TEST(RunFigure, PngHasTheSizeAndEveryColour) {
  OccupancyGrid map;
  map.width = 200;
  map.height = 120;
  map.resolution = 0.05;
  map.cells.assign(map.width * map.height, CellState::kFree);
  for (int col = 40; col < 160; ++col) {
    for (int row = 90; row < 100; ++row)
      map.At(row, col) = CellState::kOccupied;
  }
  RunRecord record;
  record.ego_radius = 0.3;
  record.object_radii[1] = 0.3;
  sim::StepTelemetry t;
  for (int k = 0; k <= 20; ++k) {
    sim::GroundTruthFrame f;
    f.k = k;
    f.ego_pose = {1.0 + 0.2 * k, 2.0, 0.0};
    f.T_world_body = At(f.ego_pose.x, f.ego_pose.y);
    sim::ObjectGroundTruth o;
    o.object_id = 1;
    o.pose = {9.0 - 0.15 * k, 3.0, M_PI};
    o.T_world_object = At(o.pose.x, o.pose.y);
    f.objects.push_back(o);
    record.ground_truth.push_back(f);
    StepRecord s;
    s.k = k;
    s.gt_ego = f.ego_pose;
    s.T_world_body_est = At(f.ego_pose.x, f.ego_pose.y - 0.1);
    record.steps.push_back(s);
    t.object_trajectories[1][k] = At(o.pose.x, o.pose.y + 0.15);
  }
  t.object_poses[1] = t.object_trajectories[1][20];
  for (int i = 1; i <= 10; ++i) {
    t.ego_plan.emplace_back(5.0 + 0.2 * i, 2.0 - 0.05 * i, 0.0);
    t.predictions[1].emplace_back(6.0 - 0.15 * i, 3.0);
  }
  t.global_path = {{1.0, 1.8}, {5.0, 1.8}, {9.5, 1.8}};
  t.local_goal = Eigen::Vector3d(7.5, 1.8, 0.0);

  RunFigureOptions options;
  options.width = 900;
  options.crop = false;
  options.title = "test";
  const cv::Mat image = DrawRunFigure(map, record, t, options);
  EXPECT_EQ(image.cols, 900);
  EXPECT_GT(image.rows, 300);
  const std::string path = ::testing::TempDir() + "/run_figure_test.png";
  std::string error;
  ASSERT_TRUE(WritePng(path, image, &error)) << error;
  const cv::Mat back = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_FALSE(back.empty());
  EXPECT_EQ(back.cols, image.cols);
  EXPECT_EQ(back.rows, image.rows);
  std::remove(path.c_str());

  const struct {
    const char* name;
    cv::Scalar color;
    int min_pixels;
  } expected[] = {
      {"ego robot (black)", run_colors::kEgoRobot, 200},
      {"ego estimation", run_colors::kEgoEstimation, 300},
      {"ego plan", run_colors::kEgoPlan, 200},
      {"global plan", run_colors::kGlobalPlan, 500},
      {"local goal", run_colors::kLocalGoal, 50},
      {"dynamic object", run_colors::kDynamicObject, 300},
      {"object estimation", run_colors::kObjectEstimation, 200},
      {"object prediction", run_colors::kObjectPrediction, 150},
      {"occupied map cells", run_colors::kOccupied, 3000},
  };
  for (const auto& e : expected) {
    EXPECT_GE(CountColor(back, e.color), e.min_pixels) << e.name;
  }
}

// Without plan, prediction and goal (e.g. the route controller) the figure
// is still drawn and those colours are only in the legend strip.
TEST(RunFigure, EmptyTelemetryStillDraws) {
  OccupancyGrid map;
  map.width = 100;
  map.height = 100;
  map.cells.assign(map.width * map.height, CellState::kFree);
  RunRecord record;
  sim::GroundTruthFrame f;
  f.ego_pose = {2.0, 2.0, 0.5};
  record.ground_truth.push_back(f);
  StepRecord s;
  record.steps.push_back(s);
  RunFigureOptions options;
  options.width = 600;
  const cv::Mat image =
      DrawRunFigure(map, record, sim::StepTelemetry(), options);
  EXPECT_EQ(image.cols, 600);
  EXPECT_GT(CountColor(image, run_colors::kEgoRobot), 100);
}

}  // namespace
}  // namespace dynojepp

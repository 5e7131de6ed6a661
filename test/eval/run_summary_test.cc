#include "dynojepp/eval/run_summary.h"

#include <cmath>
#include <sstream>
#include <string>

#include "gtest/gtest.h"

namespace dynojepp {
namespace {

SE3d At(double x, double y) {
  return SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(x, y, 0));
}

TEST(SampleStats, MedianNearestRankP95Max) {
  std::vector<double> v;
  for (int i = 100; i >= 1; --i) v.push_back(i);  // 1..100, unsorted
  const SampleStats s = ComputeSampleStats(v);
  EXPECT_EQ(s.count, 100);
  EXPECT_DOUBLE_EQ(s.median, 50.5);
  EXPECT_DOUBLE_EQ(s.p95, 95.0);  // nearest rank ceil(0.95 * 100) = 95
  EXPECT_DOUBLE_EQ(s.max, 100.0);
  const SampleStats odd = ComputeSampleStats({3.0, 1.0, 2.0});
  EXPECT_DOUBLE_EQ(odd.median, 2.0);
  EXPECT_DOUBLE_EQ(odd.p95, 3.0);
  const SampleStats empty = ComputeSampleStats({});
  EXPECT_EQ(empty.count, 0);
  EXPECT_EQ(empty.max, 0.0);
}

// A hand-made record of three frames: the ATE of the final trajectory and of
// the online estimates, the ME average and the step-time statistics.
RunRecord HandRecord() {
  RunRecord r;
  r.dt = 0.1;
  for (int k = 0; k < 3; ++k) {
    sim::GroundTruthFrame f;
    f.k = k;
    f.T_world_body = At(k, 0);
    f.ego_pose = {static_cast<double>(k), 0.0, 0.0};
    r.ground_truth.push_back(f);
  }
  for (int k = 0; k < 2; ++k) {
    StepRecord s;
    s.k = k;
    s.gt_ego = r.ground_truth[k].ego_pose;
    s.T_world_body_est = At(k, 0.3);  // online error 0.3 m
    s.step_seconds = 0.001 * (k + 1);
    s.iterations = 2 * (k + 1);
    r.steps.push_back(s);
  }
  r.last.ego_trajectory = {{0, At(0, 0.0)}, {1, At(1, 0.1)}, {2, At(2, 0.0)}};
  r.episode.status = sim::EpisodeStatus::kReachedGoal;
  r.episode.steps = 2;
  r.episode.path_length = 2.0;
  r.episode.min_object_clearance = 0.7;
  r.episode.min_static_clearance = 0.4;
  std::map<int64_t, std::map<int64_t, SE3d>> gt = {
      {1, {{0, At(0, 0)}, {1, At(1, 0)}}}};
  std::map<int64_t, std::map<int64_t, SE3d>> est = {{1, {{1, At(1.2, 0)}}}};
  (void)r.motion_error.AddStep(est, gt);  // 0.2
  est[1][1] = At(1.4, 0);
  (void)r.motion_error.AddStep(est, gt);  // 0.4
  return r;
}

TEST(RunSummary, FromAHandMadeRecord) {
  const RunSummary s = SummarizeRun(HandRecord(), "expX", "route", 0.0, 5);
  EXPECT_TRUE(s.success);
  EXPECT_EQ(s.status, "reached_goal");
  EXPECT_EQ(s.steps, 2);
  EXPECT_NEAR(s.me_t, 0.3, 1e-12);
  EXPECT_EQ(s.me_steps, 2);
  EXPECT_NEAR(s.ate, std::sqrt(0.01 / 3.0), 1e-12);
  EXPECT_NEAR(s.ate_online, 0.3, 1e-12);
  EXPECT_DOUBLE_EQ(s.step_ms.median, 1.5);
  EXPECT_DOUBLE_EQ(s.step_ms.max, 2.0);
  EXPECT_DOUBLE_EQ(s.mean_iterations, 3.0);
  EXPECT_DOUBLE_EQ(s.min_object_clearance, 0.7);

  const JsonValue j = RunSummaryToJson(s);
  ASSERT_NE(j.Find("me_t_m"), nullptr);
  EXPECT_NEAR(j.Find("me_t_m")->number(), 0.3, 1e-12);
  ASSERT_NE(j.Find("step_time_ms"), nullptr);
  EXPECT_DOUBLE_EQ(j.Find("step_time_ms")->Find("p95")->number(), 2.0);
  EXPECT_EQ(j.Find("status")->string(), "reached_goal");
  const std::string text = FormatRunSummary(s);
  EXPECT_NE(text.find("ME_t 0.3000 m"), std::string::npos) << text;
}

TEST(RunSummary, NoMotionEstimateIsNotApplicable) {
  RunRecord r = HandRecord();
  r.motion_error = MotionErrorAverager();
  const RunSummary s = SummarizeRun(r, "expX", "route", 0.0, 5);
  EXPECT_TRUE(std::isnan(s.me_t));
  EXPECT_TRUE(std::isnan(s.me_r_deg));
  EXPECT_NE(FormatRunSummary(s).find("ME_r n/a"), std::string::npos);
}

TEST(StepLog, OneRowPerStepWithTheHeader) {
  RunRecord r = HandRecord();
  r.steps[1].status = "brake, plan collides";
  const std::string csv = StepLogCsv(r);
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  const int columns =
      static_cast<int>(std::count(line.begin(), line.end(), ',')) + 1;
  EXPECT_EQ(columns, 20);
  int rows = 0;
  while (std::getline(in, line)) {
    ++rows;
    EXPECT_EQ(std::count(line.begin(), line.end(), ',') + 1, columns) << line;
  }
  EXPECT_EQ(rows, 2);
  EXPECT_NE(csv.find("0.300000"), std::string::npos);  // the position error
  EXPECT_NE(csv.find("brake; plan collides"), std::string::npos);
}

}  // namespace
}  // namespace dynojepp

#include "dynojepp/eval/run_record.h"

#include <cmath>
#include <map>
#include <string>

#include "dynojepp/sim/scenario.h"
#include "dynojepp/sim/simulator.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

SE3d Translation(double x, double y = 0.0) {
  return SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(x, y, 0));
}

// One object, ground truth L_k = T(k, 0). The estimate of the trajectory "so
// far" changes from step to step (a smoother revises old frames):
//   step 0: nothing                         -> no ME, not averaged
//   step 1: H_1 = T(1.1)                    -> E_1 = T(0.1): ME_t = 0.1
//   step 2: H_1 = T(1.0), H_2 = Rz(2°)T(1.3) -> E_1 = I,
//           E_2 = L_2^{-1} H_2 L_1 = (Rz(2°), Rz(2°)(1,0) + (1.3,0) - (2,0)),
//           ME_t = sqrt((0 + |t(E_2)|^2) / 2), ME_r = sqrt((0 + 2^2) / 2).
// The run's ME is the mean of the two defined steps.
TEST(MotionErrorAverager, PerStepAverageByHand) {
  std::map<int64_t, std::map<int64_t, SE3d>> gt;
  std::map<int64_t, std::map<int64_t, SE3d>> est;
  MotionErrorAverager averager;

  gt[7][0] = Translation(0);
  EXPECT_FALSE(averager.AddStep(est, gt).has_value());

  gt[7][1] = Translation(1);
  est[7][1] = Translation(1.1);
  auto step1 = averager.AddStep(est, gt);
  ASSERT_TRUE(step1.has_value());
  EXPECT_NEAR(step1->me_t, 0.1, 1e-12);
  EXPECT_NEAR(step1->me_r_deg, 0.0, 1e-12);

  gt[7][2] = Translation(2);
  const double a = 2.0 * M_PI / 180.0;
  est[7][1] = Translation(1.0);
  est[7][2] =
      SE3d(Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ())),
           Eigen::Vector3d(1.3, 0, 0));
  const double ex = std::cos(a) + 1.3 - 2.0, ey = std::sin(a);
  const double me_t2 = std::sqrt((ex * ex + ey * ey) / 2.0);
  const double me_r2 = std::sqrt(4.0 / 2.0);
  auto step2 = averager.AddStep(est, gt);
  ASSERT_TRUE(step2.has_value());
  EXPECT_NEAR(step2->me_t, me_t2, 1e-9);
  EXPECT_NEAR(step2->me_r_deg, me_r2, 1e-9);

  EXPECT_EQ(averager.steps(), 2);
  EXPECT_NEAR(averager.mean_me_t(), (0.1 + me_t2) / 2.0, 1e-9);
  EXPECT_NEAR(averager.mean_me_r_deg(), (0.0 + me_r2) / 2.0, 1e-9);
}

// Two objects: the per-step ME is the mean over objects of their RMSEs.
TEST(MotionErrorAverager, MeanOverObjects) {
  std::map<int64_t, std::map<int64_t, SE3d>> gt, est;
  gt[1] = {{0, Translation(0)}, {1, Translation(1)}};
  gt[2] = {{0, Translation(5)}, {1, Translation(5)}};
  est[1][1] = Translation(1.2);       // 0.2
  est[2][1] = Translation(0.0, 0.4);  // 0.4
  MotionErrorAverager averager;
  auto s = averager.AddStep(est, gt);
  ASSERT_TRUE(s.has_value());
  EXPECT_NEAR(s->me_t, 0.3, 1e-12);
}

// A controller that stands still and reports, at every step k, the true
// frame-to-frame motions of all frames <= k, each perturbed by a world
// translation of 5 cm: E_j = L_j^{-1} T(d) L_j has |t| = 0.05 exactly, so
// every step's ME_t and the run's average are 0.05, and ME_r is 0.
class OffsetMotionReporter : public sim::ReportingController {
 public:
  explicit OffsetMotionReporter(const sim::Simulator* sim) : sim_(sim) {}
  sim::EgoCommand Compute(const sim::Frame& frame) override {
    const auto gt = GroundTruthObjectPoses(sim_->ground_truth());
    telemetry_.object_motions.clear();
    for (const auto& [id, poses] : gt) {
      for (auto it = std::next(poses.begin()); it != poses.end(); ++it) {
        if (it->first > frame.k) break;
        telemetry_.object_motions[id][it->first] =
            Translation(0.03, 0.04) * it->second *
            std::prev(it)->second.inverse();
      }
    }
    telemetry_.T_world_body = sim_->ground_truth().back().T_world_body;
    return sim::EgoCommand::Velocity(0.0, 0.0);
  }
  const sim::StepTelemetry& telemetry() const override { return telemetry_; }

 private:
  const sim::Simulator* sim_;
  sim::StepTelemetry telemetry_;
};

TEST(RecordEpisode, PerStepMotionErrorOfAKnownEstimate) {
  OccupancyGrid map;
  sim::Scenario scenario = sim::LoadScenario(
      std::string(DYNOJEPP_SOURCE_DIR) + "/data/scenarios/exp03_head_on.yaml",
      &map);
  scenario.config.max_steps = 40;
  sim::Simulator simulator(scenario.config, map);
  OffsetMotionReporter controller(&simulator);
  int callbacks = 0;
  RecordOptions options;
  options.on_step = [&](const RunRecord& r, const sim::StepTelemetry&) {
    ++callbacks;
    EXPECT_EQ(r.steps.back().k + 1, static_cast<int>(r.ground_truth.size()));
  };
  const RunRecord record = RecordEpisode(&simulator, &controller, options);
  EXPECT_EQ(record.episode.status, sim::EpisodeStatus::kTimeout);
  ASSERT_EQ(record.steps.size(), 40u);
  EXPECT_EQ(callbacks, 40);
  EXPECT_EQ(record.ground_truth.size(), 41u);
  EXPECT_FALSE(record.steps[0].me_t.has_value());  // no motion at frame 0
  for (size_t k = 1; k < record.steps.size(); ++k) {
    ASSERT_TRUE(record.steps[k].me_t.has_value()) << k;
    EXPECT_NEAR(*record.steps[k].me_t, 0.05, 1e-9);
    EXPECT_NEAR(*record.steps[k].me_r_deg, 0.0, 1e-6);
  }
  EXPECT_EQ(record.motion_error.steps(), 39);
  EXPECT_NEAR(record.motion_error.mean_me_t(), 0.05, 1e-9);
  // The nearest-object gap is the ground-truth footprint gap.
  const auto& f = record.ground_truth[0];
  const double d = std::hypot(f.objects[0].pose.x - f.ego_pose.x,
                              f.objects[0].pose.y - f.ego_pose.y);
  EXPECT_NEAR(
      record.steps[0].nearest_object_gap,
      d - scenario.config.objects[0].radius - scenario.config.ego.radius,
      1e-12);
}

}  // namespace
}  // namespace dynojepp

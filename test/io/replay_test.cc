#include "dynojepp/io/replay.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "dynojepp/frontend/synthetic_rgbd.h"
#include "dynojepp/io/dataset_recorder.h"
#include "dynojepp/sim/route_controller.h"
#include "dynojepp/sim/scenario.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

using ::testing::HasSubstr;

std::string TempDir(const std::string& name) {
  return ::testing::TempDir() + "/dynojepp_" + name + "_" +
         std::to_string(::getpid());
}

// Runs the estimator in the loop on exactly what the recorder writes
// (ToDatasetFrame + ToFrameInput), then delegates to the route follower.
class EstimatingController : public sim::Controller {
 public:
  EstimatingController(const MeasurementDataset& header, sim::Controller* inner)
      : noise_(header.noise),
        estimator_(DatasetEstimatorOptions(header)),
        inner_(inner) {}
  sim::EgoCommand Compute(const sim::Frame& frame) override {
    const Status s =
        estimator_.AddFrame(ToFrameInput(noise_, ToDatasetFrame(frame)));
    EXPECT_TRUE(s.ok()) << s.message();
    return inner_->Compute(frame);
  }
  const Estimator& estimator() const { return estimator_; }

 private:
  DatasetNoise noise_;
  Estimator estimator_;
  sim::Controller* inner_;
};

double Distance(const SE3d& a, const SE3d& b) {
  return (a.inverse() * b).Log().norm();
}

TEST(ReplayTest, RecordThenReplayReproducesTheInLoopEstimates) {
  OccupancyGrid map;
  sim::Scenario scenario =
      sim::LoadScenario(std::string(DYNOJEPP_SOURCE_DIR) +
                            "/data/scenarios/exp08_two_objects.yaml",
                        &map);
  // Objects 1 and 2 come into view at frames 92 and 103.
  scenario.config.max_steps = 125;
  sim::Simulator simulator(scenario.config, map);
  sim::RouteController route(&simulator, sim::ScenarioRoute(scenario), 0.7);
  const RecorderOptions recorder_options = RecorderOptionsFor(scenario);
  EstimatingController in_loop(
      DatasetHeaderFor(scenario.config, recorder_options), &route);
  DatasetRecorder recorder(&simulator, &in_loop, recorder_options);
  sim::RunEpisode(&simulator, &recorder);
  const std::string dir = TempDir("record_replay");
  std::filesystem::remove_all(dir);
  recorder.Save(dir);

  const MeasurementDataset dataset = ReadMeasurementDataset(dir);
  int progress_calls = 0;
  ReplayOptions options;
  options.plan = false;  // the estimator alone, as in the loop
  options.progress = [&](int done, int total, double) {
    ++progress_calls;
    EXPECT_EQ(done, progress_calls);
    EXPECT_EQ(total, static_cast<int>(dataset.frames.size()));
  };
  const Result<ReplayResult> result =
      ReplayDataset(dataset, DatasetEstimatorOptions(dataset), options, dir);
  ASSERT_TRUE(result.ok()) << result.message();
  const ReplayResult& r = *result;
  EXPECT_EQ(progress_calls, r.frames);
  EXPECT_EQ(r.frames, 125);
  EXPECT_GT(r.object_observations, 0);

  // Same inputs (the recording writes 17 significant digits), same
  // single-threaded solver, and the window removes factors in insertion
  // order (Window::RemoveBlock; before that fix the two instances differed
  // by up to 3.5e-12 in the poses and 7.5e-9 in the motions): the replayed
  // estimates equal the in-loop ones bit for bit.
  double max_pose = 0.0, max_motion = 0.0, max_object = 0.0;
  const Estimator& e = in_loop.estimator();
  const std::map<int64_t, SE3d> trajectory = e.Trajectory();
  ASSERT_EQ(r.trajectory.size(), trajectory.size());
  for (const auto& [k, X] : trajectory) {
    max_pose = std::max(max_pose, Distance(r.trajectory.at(k), X));
  }
  int motions = 0;
  for (int64_t j : e.Objects()) {
    const std::map<int64_t, SE3d> m = e.FrameToFrameMotions(j);
    ASSERT_EQ(r.object_motions.at(j).size(), m.size());
    for (const auto& [k, H] : m) {
      max_motion =
          std::max(max_motion, Distance(r.object_motions.at(j).at(k), H));
      ++motions;
    }
    for (int64_t k : e.ObjectFrames(j)) {
      max_object =
          std::max(max_object,
                   Distance(r.object_poses.at(j).at(k), *e.ObjectPose(j, k)));
    }
  }
  EXPECT_GT(motions, 10);
  std::printf(
      "replay vs in-loop: poses %.3g, motions %.3g, object poses %.3g; "
      "replay %.1f fps\n",
      max_pose,
      max_motion,
      max_object,
      r.frames_per_second());
  EXPECT_EQ(max_pose, 0.0);
  EXPECT_EQ(max_motion, 0.0);
  EXPECT_EQ(max_object, 0.0);

  // Metrics against the recorded ground truth: the same numbers as the
  // in-loop estimates give.
  ASSERT_TRUE(r.metrics);
  EXPECT_EQ(r.metrics->ate,
            AbsoluteTrajectoryError(trajectory, r.gt_trajectory));
  EXPECT_LT(r.metrics->ate, 0.2);
  EXPECT_EQ(r.metrics->me.per_object.size(), 2u);
  EXPECT_FALSE(r.map_path.empty());

  // Outputs.
  const std::string out = dir + "/replay";
  WriteReplayOutputs(r, out);
  std::ifstream tum(out + "/camera_trajectory.tum");
  std::string line;
  int rows = 0;
  while (std::getline(tum, line)) rows += line[0] != '#';
  EXPECT_EQ(rows, r.frames);
  std::ifstream csv(out + "/object_motion_log.csv");
  std::getline(csv, line);
  EXPECT_EQ(line,
            "frame_id,object_id,tx,ty,tz,qx,qy,qz,qw,gt_tx,gt_ty,gt_tz,"
            "gt_qx,gt_qy,gt_qz,gt_qw");
  rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, motions);
  for (const char* f : {"object_pose_log.csv",
                        "camera_pose_log.csv",
                        "groundtruth.tum",
                        "metrics.json",
                        "replay.png"}) {
    EXPECT_TRUE(std::filesystem::exists(out + "/" + f)) << f;
  }
  std::filesystem::remove_all(dir);
}

// Open-loop DynoJEPP on a recorded run: every frame gets a plan from the
// estimated pose and, once an object has two motion estimates, predictions.
TEST(ReplayTest, PlansOpenLoopWhenTheDatasetHasAMapAndAGoal) {
  OccupancyGrid map;
  sim::Scenario scenario = sim::LoadScenario(
      std::string(DYNOJEPP_SOURCE_DIR) + "/data/scenarios/exp03_head_on.yaml",
      &map);
  scenario.config.max_steps = 55;  // object 1 is seen from frame 41
  sim::Simulator simulator(scenario.config, map);
  sim::RouteController route(&simulator, sim::ScenarioRoute(scenario), 0.7);
  DatasetRecorder recorder(&simulator, &route, RecorderOptionsFor(scenario));
  sim::RunEpisode(&simulator, &recorder);
  const std::string dir = TempDir("plan_replay");
  std::filesystem::remove_all(dir);
  recorder.Save(dir);
  const MeasurementDataset dataset = ReadMeasurementDataset(dir);
  ReplayOptions options;
  options.horizon = 10;
  const Result<ReplayResult> result =
      ReplayDataset(dataset, DatasetEstimatorOptions(dataset), options, dir);
  ASSERT_TRUE(result.ok()) << result.message();
  const ReplayResult& r = *result;
  ASSERT_TRUE(r.planned);
  EXPECT_EQ(r.flow, "directed");
  EXPECT_EQ(r.frames, 55);
  EXPECT_EQ(static_cast<int>(r.plans.size()), r.frames);
  ASSERT_TRUE(r.metrics);
  std::printf(
      "open-loop replay: %d failed steps (%s), %zu frames with "
      "predictions, ATE %.4f m, ME_t %.4f m, %.1f fps\n",
      r.failed_steps,
      r.first_failure.c_str(),
      r.predictions.size(),
      r.metrics->ate,
      r.metrics->me.me_t,
      r.frames_per_second());
  EXPECT_EQ(r.failed_steps, 0) << r.first_failure;
  for (const auto& [k, plan] : r.plans) {
    ASSERT_EQ(plan.size(), 10u) << k;
    // The first planned pose is one step (<= v_max dt + slack) from X_k.
    const Eigen::Vector2d x = r.trajectory.at(k).translation().head<2>();
    EXPECT_LT((plan[0].head<2>() - x).norm(), 0.15) << k;
  }
  EXPECT_GE(r.predictions.size(), 8u);  // frames 43.. with object 1
  EXPECT_LT(r.metrics->ate, 0.2);
  WriteReplayOutputs(r, dir + "/replay");
  EXPECT_TRUE(std::filesystem::exists(dir + "/replay/plans.csv"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/replay/predictions.csv"));
  // plan = false: the estimator alone on the same dataset.
  options.plan = false;
  const Result<ReplayResult> alone =
      ReplayDataset(dataset, DatasetEstimatorOptions(dataset), options, dir);
  ASSERT_TRUE(alone.ok());
  EXPECT_FALSE(alone->planned);
  EXPECT_TRUE(alone->plans.empty());
  std::filesystem::remove_all(dir);
}

TEST(ReplayTest, MaxFramesAndBadOptions) {
  MeasurementDataset d;
  d.dt = 0.1;
  for (int k = 0; k < 4; ++k) {
    DatasetFrame f;
    f.frame = k;
    f.time = 0.1 * k;
    if (k > 0) f.odometry = SE3d();
    for (int t = 0; t < 4; ++t) {
      f.points.push_back(
          {t, kStaticObject, Eigen::Vector3d(0.3 * t - 0.5, 0.2 * t, 3.0)});
    }
    d.frames.push_back(f);
  }
  ReplayOptions options;
  options.max_frames = 2;
  Result<ReplayResult> r =
      ReplayDataset(d, DatasetEstimatorOptions(d), options);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->frames, 2);
  EXPECT_FALSE(r->metrics);
  EstimatorOptions bad = DatasetEstimatorOptions(d);
  bad.window_size = 1;
  EXPECT_FALSE(ReplayDataset(d, bad, ReplayOptions()).ok());
}

TEST(ReplayTest, EstimatorConfigFile) {
  const std::string path = TempDir("config") + ".yaml";
  {
    std::ofstream out(path);
    out << "window_size: 6\nhuber_threshold: 1.5\n"
           "point_marginalization: drop_observations\n"
           "stagger_static_tracks: false\nmax_motion_init_rotation: 0.25\n";
  }
  EstimatorOptions o;
  ASSERT_TRUE(o.stagger_static_tracks);
  ASSERT_NE(o.max_motion_init_rotation, 0.25);
  ApplyEstimatorConfig(path, &o);
  EXPECT_EQ(o.window_size, 6);
  EXPECT_EQ(o.huber_threshold, 1.5);
  EXPECT_EQ(o.point_marginalization, PointMarginalization::kDropObservations);
  EXPECT_FALSE(o.stagger_static_tracks);
  EXPECT_EQ(o.max_motion_init_rotation, 0.25);
  for (const char* bad :
       {"stagger_static_tracks: maybe\n", "max_motion_init_rotation: nan\n"}) {
    {
      std::ofstream out(path);
      out << "window_size: 6\n" << bad;
    }
    EXPECT_THROW(ApplyEstimatorConfig(path, &o), ParseError) << bad;
  }
  {
    std::ofstream out(path);
    out << "window_size: 6\nwindow_sise: 4\n";
  }
  try {
    ApplyEstimatorConfig(path, &o);
    ADD_FAILURE() << "unknown key accepted";
  } catch (const ParseError& e) {
    EXPECT_THAT(e.what(), HasSubstr(":2: window_sise: unknown key"));
  }
  std::filesystem::remove(path);
}

TEST(ReplayTest, ProgressBar) {
  EXPECT_EQ(ProgressBar(5, 10, 2.0),
            "[###############...............] 5/10 frames  2.0 s  2.5 fps");
}

// A rendered image sequence (VDO-SLAM layout) through the RGB-D frontend and
// the estimator, with visual odometry from the frontend's background fit.
TEST(ReplayTest, VdoSequenceReplaysWithStaticAndDynamicPoints) {
  SyntheticRgbdSettings settings = SyntheticRgbdSettings::Default();
  settings.num_frames = 20;
  const std::string dir = TempDir("vdo_replay");
  std::filesystem::remove_all(dir);
  WriteSyntheticVdoSequence(SyntheticRgbdScene(settings), dir);
  const VdoDataset dataset = VdoDataset::Open(dir);
  std::vector<int> static_per_frame;
  const Result<ReplayResult> result = ReplayVdoDataset(
      dataset, VdoReplayOptions(), EstimatorOptions(), ReplayOptions());
  ASSERT_TRUE(result.ok()) << result.message();
  const ReplayResult& r = *result;
  EXPECT_EQ(r.frames, 20);
  EXPECT_GT(r.static_observations, 100 * 20);
  EXPECT_GT(r.object_observations, 50 * 20);
  ASSERT_TRUE(r.metrics);
  // Both boxes get motions in (almost) every frame.
  ASSERT_EQ(r.metrics->me.per_object.size(), 2u);
  for (const auto& [j, e] : r.metrics->me.per_object) {
    EXPECT_GE(e.frames, 15) << j;
  }
  // Bounds from the measured values (README, "Recorded datasets").
  EXPECT_LT(r.metrics->ate, 0.05);
  EXPECT_LT(r.metrics->me.me_t, 0.05);
  EXPECT_LT(r.metrics->me.me_r_deg, 2.0);
  std::printf(
      "VDO replay: ATE %.4f m, RPE %.4f m / %.3f deg, ME_t %.4f m, "
      "ME_r %.3f deg, %.1f fps\n",
      r.metrics->ate,
      r.metrics->rpe.rmse_t,
      r.metrics->rpe.rmse_r_deg,
      r.metrics->me.me_t,
      r.metrics->me.me_r_deg,
      r.frames_per_second());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace dynojepp

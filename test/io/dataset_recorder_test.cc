#include "dynojepp/io/dataset_recorder.h"

#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "dynojepp/sim/route_controller.h"
#include "dynojepp/sim/scenario.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

std::string ScenarioPath(const std::string& name) {
  return std::string(DYNOJEPP_SOURCE_DIR) + "/data/scenarios/" + name;
}

void ExpectSamePose(const SE3d& a, const SE3d& b) {
  double pa[7], pb[7];
  a.ToArray(pa);
  b.ToArray(pb);
  for (int i = 0; i < 7; ++i) EXPECT_EQ(pa[i], pb[i]) << i;
}

TEST(DatasetRecorderTest, RecordsEveryFrameAndDelegates) {
  OccupancyGrid map;
  sim::Scenario scenario =
      sim::LoadScenario(ScenarioPath("exp08_two_objects.yaml"), &map);
  scenario.config.max_steps = 100;  // object 1 is seen from frame 92

  // Reference run without the recorder.
  sim::Simulator plain(scenario.config, map);
  sim::RouteController plain_route(&plain, sim::ScenarioRoute(scenario), 0.7);
  std::vector<sim::Frame> seen;
  while (plain.status() == sim::EpisodeStatus::kRunning) {
    seen.push_back(plain.frame());
    plain.Step(plain_route.Compute(plain.frame()));
  }

  sim::Simulator simulator(scenario.config, map);
  sim::RouteController route(&simulator, sim::ScenarioRoute(scenario), 0.7);
  DatasetRecorder recorder(&simulator, &route, RecorderOptionsFor(scenario));
  sim::RunEpisode(&simulator, &recorder);
  // The recorder does not change the run.
  EXPECT_EQ(simulator.summary().steps, plain.summary().steps);
  ExpectSamePose(simulator.ground_truth().back().T_world_body,
                 plain.ground_truth().back().T_world_body);

  const MeasurementDataset d = recorder.dataset();
  ASSERT_EQ(d.frames.size(), seen.size());
  EXPECT_EQ(d.object_ids, (std::vector<int64_t>{1, 2}));
  EXPECT_EQ(d.dt, scenario.config.dt);
  ExpectSamePose(d.T_body_camera, scenario.config.camera.T_body_camera);
  EXPECT_EQ(d.noise.depth_sigma, scenario.config.camera.depth_sigma);
  EXPECT_EQ(d.noise.odometry_sigma_translation,
            scenario.config.pose_sensors.odometry_sigma_translation);
  EXPECT_EQ(d.map, scenario.map_path);
  ASSERT_TRUE(d.goal);
  EXPECT_EQ(d.goal->x(), scenario.config.ego_goal.x);
  int object_points = 0;
  for (size_t i = 0; i < seen.size(); ++i) {
    const DatasetFrame& f = d.frames[i];
    EXPECT_EQ(f.frame, seen[i].k);
    ASSERT_EQ(f.points.size(),
              seen[i].static_points.size() + seen[i].object_points.size());
    EXPECT_EQ(f.odometry.has_value(), i > 0);
    EXPECT_EQ(f.global_pose.has_value(), seen[i].global_pose.has_value());
    ASSERT_TRUE(f.T_world_body);
    ExpectSamePose(*f.T_world_body, plain.ground_truth()[i].T_world_body);
    EXPECT_EQ(f.objects.size(), plain.ground_truth()[i].objects.size());
    for (const DatasetPoint& p : f.points) object_points += p.object_id >= 0;
  }
  EXPECT_GT(object_points, 0);

  // Saved, it validates and reads back exactly; the map path is rewritten
  // relative to the dataset and still resolves to the scenario's map.
  const std::string dir =
      ::testing::TempDir() + "/dynojepp_recorder_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  recorder.Save(dir);
  const Status valid = ValidateMeasurementDataset(dir);
  ASSERT_TRUE(valid.ok()) << valid.message();
  const MeasurementDataset back = ReadMeasurementDataset(dir);
  EXPECT_TRUE(std::filesystem::equivalent(ResolveDatasetMap(back, dir),
                                          scenario.map_path));
  ASSERT_EQ(back.frames.size(), d.frames.size());
  for (size_t i = 0; i < d.frames.size(); ++i) {
    ASSERT_EQ(back.frames[i].points.size(), d.frames[i].points.size());
    for (size_t p = 0; p < d.frames[i].points.size(); ++p) {
      EXPECT_EQ(back.frames[i].points[p].p_camera,
                d.frames[i].points[p].p_camera);
    }
  }
  std::filesystem::remove_all(dir);
}

TEST(DatasetRecorderTest, RecordWithoutDelegating) {
  OccupancyGrid map;
  sim::Scenario scenario =
      sim::LoadScenario(ScenarioPath("exp03_head_on.yaml"), &map);
  scenario.config.max_steps = 6;
  sim::Simulator simulator(scenario.config, map);
  sim::RouteController route(&simulator, sim::ScenarioRoute(scenario), 0.7);
  DatasetRecorder recorder(&simulator, nullptr, RecorderOptionsFor(scenario));
  while (simulator.status() == sim::EpisodeStatus::kRunning) {
    const sim::EgoCommand command = route.Compute(simulator.frame());
    recorder.Record(simulator.frame());  // as a per-step hook would
    simulator.Step(command);
  }
  const MeasurementDataset d = recorder.dataset();
  ASSERT_EQ(d.frames.size(), 6u);
  EXPECT_EQ(d.frames.back().frame, 5);
  EXPECT_GT(d.frames.back().velocity->x(), 0.0);  // the route follower moved
}

TEST(DatasetRecorderTest, ScopedRecordingWrapsAndSaves) {
  OccupancyGrid map;
  sim::Scenario scenario =
      sim::LoadScenario(ScenarioPath("exp03_head_on.yaml"), &map);
  scenario.config.max_steps = 5;
  const std::string dir =
      ::testing::TempDir() + "/dynojepp_scoped_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  sim::Simulator simulator(scenario.config, map);
  sim::RouteController route(&simulator, sim::ScenarioRoute(scenario), 0.7);
  sim::Controller* controller = &route;
  {
    ScopedRecording none("", scenario, &simulator, &controller);
    EXPECT_EQ(controller, &route);
  }
  {
    ScopedRecording recording(dir, scenario, &simulator, &controller);
    EXPECT_EQ(controller, recording.recorder());
    sim::RunEpisode(&simulator, controller);
  }
  const MeasurementDataset d = ReadMeasurementDataset(dir);
  EXPECT_EQ(d.frames.size(), 5u);  // frames 0..4 reached the controller
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace dynojepp

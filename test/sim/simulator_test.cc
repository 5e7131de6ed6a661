#include "dynojepp/sim/simulator.h"

#include <cmath>
#include <cstring>

#include "dynojepp/geometry/se2.h"
#include "dynojepp/sim/controller.h"
#include "dynojepp/sim/scenario.h"
#include "gtest/gtest.h"
#include "test/sim/test_grids.h"

namespace dynojepp {
namespace sim {
namespace {

Scenario Load(const std::string& name, OccupancyGrid* map) {
  return LoadScenario(testing::ScenarioDir() + "/" + name + ".yaml", map);
}

// A fixed, wiggly command sequence.
EgoCommand Wiggle(int k) {
  return EgoCommand::Velocity(0.6, 0.1 * std::sin(0.1 * k));
}

template <typename T>
bool SameBits(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}

bool SameVec(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return SameBits(a.x(), b.x()) && SameBits(a.y(), b.y()) &&
         SameBits(a.z(), b.z());
}

bool SamePose(const SE3d& a, const SE3d& b) {
  double pa[7], pb[7];
  a.ToArray(pa);
  b.ToArray(pb);
  return std::memcmp(pa, pb, sizeof(pa)) == 0;
}

// Bit-exact comparison of two frame streams.
bool SameFrames(const Frame& a, const Frame& b) {
  if (a.k != b.k || a.static_points.size() != b.static_points.size() ||
      a.object_points.size() != b.object_points.size() ||
      a.odometry.has_value() != b.odometry.has_value() ||
      a.global_pose.has_value() != b.global_pose.has_value()) {
    return false;
  }
  for (size_t i = 0; i < a.static_points.size(); ++i) {
    if (a.static_points[i].track_id != b.static_points[i].track_id ||
        !SameVec(a.static_points[i].p_camera, b.static_points[i].p_camera)) {
      return false;
    }
  }
  for (size_t i = 0; i < a.object_points.size(); ++i) {
    if (a.object_points[i].track_id != b.object_points[i].track_id ||
        a.object_points[i].object_id != b.object_points[i].object_id ||
        !SameVec(a.object_points[i].p_camera, b.object_points[i].p_camera)) {
      return false;
    }
  }
  if (a.odometry &&
      !SamePose(a.odometry->T_prev_curr, b.odometry->T_prev_curr)) {
    return false;
  }
  if (a.global_pose &&
      (!SameVec(a.global_pose->p_world, b.global_pose->p_world) ||
       !SameBits(a.global_pose->yaw, b.global_pose->yaw))) {
    return false;
  }
  return true;
}

std::vector<Frame> Record(const SimulatorConfig& config,
                          const OccupancyGrid& map,
                          int steps,
                          std::vector<GroundTruthFrame>* gt = nullptr) {
  Simulator sim(config, map);
  std::vector<Frame> frames{sim.frame()};
  for (int k = 0; k < steps && sim.status() == EpisodeStatus::kRunning; ++k) {
    sim.Step(Wiggle(k));
    frames.push_back(sim.frame());
  }
  if (gt != nullptr) *gt = sim.ground_truth();
  return frames;
}

TEST(SimulatorTest, SameSeedIsBitIdenticalDifferentSeedDiffers) {
  OccupancyGrid map;
  Scenario s = Load("exp08_two_objects", &map);
  std::vector<GroundTruthFrame> gt_a, gt_b, gt_c;
  const std::vector<Frame> a = Record(s.config, map, 120, &gt_a);
  const std::vector<Frame> b = Record(s.config, map, 120, &gt_b);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.size(), 121u);
  size_t object_measurements = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_TRUE(SameFrames(a[k], b[k])) << "frame " << k;
    object_measurements += a[k].object_points.size();
  }
  EXPECT_GT(object_measurements, 100u);  // the objects are seen
  s.config.seed += 1;
  const std::vector<Frame> c = Record(s.config, map, 120, &gt_c);
  int differing = 0;
  for (size_t k = 0; k < std::min(a.size(), c.size()); ++k) {
    if (!SameFrames(a[k], c[k])) ++differing;
  }
  EXPECT_GT(differing, static_cast<int>(a.size()) - 2);
  // Noise never changes the physics: the ground truth is the same.
  ASSERT_EQ(gt_a.size(), gt_c.size());
  for (size_t k = 0; k < gt_a.size(); ++k) {
    EXPECT_TRUE(SamePose(gt_a[k].T_world_body, gt_c[k].T_world_body));
    for (size_t j = 0; j < gt_a[k].objects.size(); ++j) {
      EXPECT_TRUE(SamePose(gt_a[k].objects[j].T_world_object,
                           gt_c[k].objects[j].T_world_object));
    }
  }
}

TEST(SimulatorTest, NoiseFreeMeasurementsMatchTheGroundTruth) {
  OccupancyGrid map;
  Scenario s = Load("exp03_head_on", &map);
  s.config.camera.depth_sigma = 0.0;
  s.config.pose_sensors.odometry_sigma_translation = 0.0;
  s.config.pose_sensors.odometry_sigma_rotation = 0.0;
  s.config.pose_sensors.gps_sigma_position = 0.0;
  s.config.pose_sensors.gps_sigma_yaw = 0.0;
  s.config.pose_sensors.gps_rate = 2.0;
  Simulator sim(s.config, map);
  const std::vector<Eigen::Vector3d> body =
      ObjectBodyPoints(s.config.objects[0]);
  const int first_object_track =
      static_cast<int>(sim.sensor().landmarks().size());
  int object_points = 0;
  int gps = 0;
  for (int k = 0; k < 60; ++k) {
    const Frame& f = sim.frame();
    const GroundTruthFrame& gt = sim.ground_truth().back();
    ASSERT_EQ(gt.k, f.k);
    const SE3d T_camera_world = (gt.T_world_body * f.T_body_camera).inverse();
    for (const StaticPointMeasurement& m : f.static_points) {
      const Eigen::Vector3d expected =
          T_camera_world * sim.sensor().landmarks()[m.track_id].p_world;
      EXPECT_LT((m.p_camera - expected).norm(), 1e-12);
    }
    for (const ObjectPointMeasurement& m : f.object_points) {
      EXPECT_EQ(m.object_id, 1);
      const Eigen::Vector3d expected = T_camera_world *
                                       gt.objects[0].T_world_object *
                                       body[m.track_id - first_object_track];
      EXPECT_LT((m.p_camera - expected).norm(), 1e-12);
      ++object_points;
    }
    EXPECT_DOUBLE_EQ(gt.objects[0].T_world_object.translation().z(), 0.3);
    if (k > 0) {
      ASSERT_TRUE(f.odometry.has_value());
      const SE3d& prev = sim.ground_truth()[k - 1].T_world_body;
      EXPECT_LT(((prev.inverse() * gt.T_world_body).inverse() *
                 f.odometry->T_prev_curr)
                    .Log()
                    .norm(),
                1e-12);
    } else {
      EXPECT_FALSE(f.odometry.has_value());
    }
    if (f.global_pose) {
      ++gps;
      EXPECT_EQ(k % 5, 0);
      EXPECT_LT((f.global_pose->p_world - gt.T_world_body.translation()).norm(),
                1e-12);
    }
    sim.Step(EgoCommand::Velocity(0.3, 0.0));
  }
  EXPECT_GT(object_points, 50);
  EXPECT_EQ(gps, 12);
}

TEST(SimulatorTest, StraightDriveReachesTheGoal) {
  OccupancyGrid map;
  const Scenario s = Load("exp02_static_aisle", &map);
  Simulator sim(s.config, map);
  while (sim.status() == EpisodeStatus::kRunning) {
    sim.Step(EgoCommand::Velocity(0.7, 0.0));
  }
  EXPECT_EQ(sim.status(), EpisodeStatus::kReachedGoal);
  // 18.2 m at 0.07 m per step, stopping within 0.3 m of the goal.
  EXPECT_EQ(sim.summary().steps, 256);
  EXPECT_NEAR(sim.summary().path_length, 256 * 0.07, 1e-9);
  // Box B4 at y <= 6.6 passes 0.2 m below the footprint.
  EXPECT_NEAR(sim.summary().min_static_clearance, 0.2, 1e-9);
  // Nothing happens after the end.
  EXPECT_EQ(sim.Step(EgoCommand::Velocity(1.0, 0.0)),
            EpisodeStatus::kReachedGoal);
  EXPECT_EQ(sim.k(), 256);
}

TEST(SimulatorTest, DrivingIntoAShelfIsAStaticCollision) {
  OccupancyGrid map;
  Scenario s = Load("exp02_static_aisle", &map);
  s.config.ego_start.theta = M_PI / 2;  // facing shelf R2 at y = 8.2
  Simulator sim(s.config, map);
  while (sim.status() == EpisodeStatus::kRunning) {
    sim.Step(EgoCommand::Velocity(0.35, 0.0));
  }
  EXPECT_EQ(sim.status(), EpisodeStatus::kStaticCollision);
  // Contact when the centre reaches y = 7.9, detected at the first substep
  // instant at or after it (0.035 m apart).
  EXPECT_GE(sim.ego_pose().y, 7.9);
  EXPECT_LT(sim.ego_pose().y, 7.9 + 0.035 + 1e-9);
  EXPECT_EQ(sim.summary().steps, 23);  // 0.8 m / 0.35 m/s = 2.29 s
}

TEST(SimulatorTest, StandingInTheWayOfAnObjectIsAnObjectCollision) {
  OccupancyGrid map;
  const Scenario s = Load("exp03_head_on", &map);
  Simulator sim(s.config, map);
  while (sim.status() == EpisodeStatus::kRunning) {
    sim.Step(EgoCommand::Velocity(0.0, 0.0));
  }
  EXPECT_EQ(sim.status(), EpisodeStatus::kObjectCollision);
  EXPECT_EQ(sim.summary().colliding_object_id, 1);
  EXPECT_LT(sim.summary().min_object_clearance, 0.0);
  EXPECT_GT(sim.summary().min_object_clearance, -0.02);
  // The object covered 19 - 3 - 0.6 = 15.4 m at <= 0.8 m/s.
  EXPECT_GT(sim.summary().steps, 190);
}

TEST(SimulatorTest, AccelerationCommandsAndLimits) {
  OccupancyGrid map;
  const Scenario s = Load("exp02_static_aisle", &map);
  Simulator sim(s.config, map);
  for (int k = 0; k < 10; ++k) sim.Step(EgoCommand::Acceleration(0.5, 0.1));
  EXPECT_NEAR(sim.ego_twist().v, 0.5, 1e-12);
  EXPECT_NEAR(sim.ego_twist().omega, 0.1, 1e-12);
  EXPECT_NEAR(sim.frame().executed_velocity.v, 0.5, 1e-12);
  // v_{k+1} = v_k + a dt is held over the step (paper Sec. V-D): after the
  // first step the ego moved 0.05 * 0.1 m.
  EXPECT_NEAR(
      sim.ground_truth()[1].ego_pose.x - s.config.ego_start.x, 0.005, 1e-6);
  for (int k = 0; k < 8; ++k) sim.Step(EgoCommand::Acceleration(1.0, -3.0));
  ASSERT_EQ(sim.status(), EpisodeStatus::kRunning);
  EXPECT_DOUBLE_EQ(sim.ego_twist().v, s.config.ego.max_speed);
  EXPECT_DOUBLE_EQ(sim.ego_twist().omega, -s.config.ego.max_yaw_rate);
  // A non-finite command stops the robot and is counted.
  sim.Step(EgoCommand::Velocity(std::nan(""), 0.0));
  EXPECT_EQ(sim.ego_twist().v, 0.0);
  EXPECT_EQ(sim.ego_twist().omega, 0.0);
  EXPECT_EQ(sim.summary().invalid_commands, 1);
}

class ConstantController : public Controller {
 public:
  EgoCommand Compute(const Frame& frame) override {
    ks.push_back(frame.k);
    return EgoCommand::Velocity(1.0, 0.0);
  }
  std::vector<int> ks;
};

TEST(SimulatorTest, RunEpisodeCallsTheControllerOncePerFrame) {
  OccupancyGrid map;
  Scenario s = Load("exp02_static_aisle", &map);
  s.config.max_steps = 50;
  Simulator sim(s.config, map);
  ConstantController controller;
  const EpisodeSummary summary = RunEpisode(&sim, &controller);
  EXPECT_EQ(summary.status, EpisodeStatus::kTimeout);
  EXPECT_EQ(summary.steps, 50);
  ASSERT_EQ(controller.ks.size(), 50u);
  for (int k = 0; k < 50; ++k) EXPECT_EQ(controller.ks[k], k);
  EXPECT_EQ(sim.ground_truth().size(), 51u);
}

}  // namespace
}  // namespace sim
}  // namespace dynojepp

#include "dynojepp/eval/random_scenarios.h"

#include <cmath>
#include <filesystem>
#include <queue>
#include <set>
#include <string>
#include <vector>

#include "dynojepp/map/map_io.h"
#include "dynojepp/planning/global_planner.h"
#include "dynojepp/sim/collision.h"
#include "dynojepp/sim/scenario.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

const std::string kSource = DYNOJEPP_SOURCE_DIR;

sim::SimulatorConfig BaseConfig() {
  return sim::ReadScenario(kSource + "/data/scenarios/exp03_head_on.yaml")
      .config;
}

// Independent of the A* planner: 8-connected flood fill over the cells a
// disc of `radius` fits on (exact disc test, sim/collision.h).
bool Connected(const OccupancyGrid& map,
               const Eigen::Vector2d& a,
               const Eigen::Vector2d& b,
               double radius) {
  const auto free = [&](int row, int col) {
    return map.InBounds(row, col) && map.At(row, col) == CellState::kFree &&
           !sim::DiscHitsOccupied(
               map, map.CellCenterX(col), map.CellCenterY(row), radius);
  };
  const int r0 = map.CellRow(a.y()), c0 = map.CellCol(a.x());
  const int r1 = map.CellRow(b.y()), c1 = map.CellCol(b.x());
  if (!free(r0, c0) || !free(r1, c1)) return false;
  std::vector<char> seen(map.cells.size(), 0);
  std::queue<std::pair<int, int>> q;
  q.push({r0, c0});
  seen[r0 * map.width + c0] = 1;
  while (!q.empty()) {
    const auto [r, c] = q.front();
    q.pop();
    if (r == r1 && c == c1) return true;
    for (int dr = -1; dr <= 1; ++dr) {
      for (int dc = -1; dc <= 1; ++dc) {
        const int nr = r + dr, nc = c + dc;
        if (!map.InBounds(nr, nc) || seen[nr * map.width + nc]) continue;
        if (!free(nr, nc)) continue;
        seen[nr * map.width + nc] = 1;
        q.push({nr, nc});
      }
    }
  }
  return false;
}

class RandomScenarioTest : public ::testing::Test {
 protected:
  void SetUp() override {
    map_path_ = kSource + "/data/maps/warehouse.yaml";
    map_ = LoadOccupancyGrid(map_path_);
    esdf_ = std::make_unique<Esdf>(map_);
    base_ = BaseConfig();
  }
  RandomScenario Generate(std::uint32_t seed,
                          const RandomScenarioOptions& options = {}) {
    RandomScenario r;
    std::string error;
    EXPECT_TRUE(GenerateRandomScenario(
        map_, *esdf_, map_path_, seed, base_, options, &r, &error))
        << error;
    return r;
  }
  std::string map_path_;
  OccupancyGrid map_;
  std::unique_ptr<Esdf> esdf_;
  sim::SimulatorConfig base_;
};

TEST_F(RandomScenarioTest, ReproducibleFromMapAndSeed) {
  const std::string a = ScenarioFileText(Generate(7).scenario);
  const std::string b = ScenarioFileText(Generate(7).scenario);
  const std::string c = ScenarioFileText(Generate(8).scenario);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  EXPECT_EQ(Generate(7).scenario.name, "random_warehouse_7");
  EXPECT_EQ(Generate(7).scenario.config.seed, 7u);
}

// Over many seeds: start and goal are free with margin and connected (flood
// fill), the global path lies on free cells with the ego's clearance and
// has a length in range, objects are valid and every count and kind shows
// up; max_steps follows the formula.
TEST_F(RandomScenarioTest, StartsGoalsFreeAndReachablePathsValid) {
  RandomScenarioOptions options;
  std::set<int> counts;
  std::set<RandomObjectKind> kinds;
  const double r = base_.ego.radius;
  for (std::uint32_t seed = 1; seed <= 30; ++seed) {
    SCOPED_TRACE(seed);
    const RandomScenario s = Generate(seed, options);
    const sim::SimulatorConfig& c = s.scenario.config;
    const Eigen::Vector2d start(c.ego_start.x, c.ego_start.y);
    const Eigen::Vector2d goal(c.ego_goal.x, c.ego_goal.y);
    for (const Eigen::Vector2d& p : {start, goal}) {
      EXPECT_EQ(map_.At(map_.CellRow(p.y()), map_.CellCol(p.x())),
                CellState::kFree);
      EXPECT_FALSE(sim::DiscHitsOccupied(
          map_, p.x(), p.y(), r + options.start_margin - 0.03));
    }
    EXPECT_TRUE(Connected(map_, start, goal, r - map_.resolution));
    ASSERT_GE(s.global_path.size(), 2u);
    EXPECT_LT((s.global_path.front() - start).norm(), 1e-9);
    EXPECT_LT((s.global_path.back() - goal).norm(), 1e-9);
    EXPECT_NEAR(PathLength(s.global_path), s.global_path_length, 1e-9);
    EXPECT_GE(s.global_path_length, options.min_path_length);
    EXPECT_LE(s.global_path_length, options.max_path_length);
    for (const Eigen::Vector2d& p : ResamplePath(s.global_path, 0.05)) {
      ASSERT_FALSE(
          sim::DiscHitsOccupied(map_, p.x(), p.y(), r - map_.resolution))
          << p.transpose();
    }
    EXPECT_NO_THROW(sim::ValidateScenario(s.scenario, map_));
    ASSERT_EQ(s.object_kinds.size(), c.objects.size());
    EXPECT_LE(static_cast<int>(c.objects.size()), options.max_objects);
    counts.insert(static_cast<int>(c.objects.size()));
    for (size_t j = 0; j < c.objects.size(); ++j) {
      const sim::ObjectSpec& o = c.objects[j];
      kinds.insert(s.object_kinds[j]);
      EXPECT_EQ(o.id, static_cast<int>(j) + 1);
      EXPECT_GE(o.radius, options.object_radius_min);
      EXPECT_LE(o.radius, options.object_radius_max);
      const Eigen::Vector2d first(o.waypoints.front().x, o.waypoints.front().y);
      EXPECT_GE((first - start).norm(), r + o.radius + 1.0 - 1e-9);
      if (s.object_kinds[j] == RandomObjectKind::kStanding) {
        EXPECT_EQ(o.speed, 0.0);
      } else {
        EXPECT_GE(o.speed, options.object_speed_min);
        EXPECT_LE(o.speed, options.object_speed_max);
      }
      EXPECT_EQ(o.behaviour == sim::ObjectBehaviour::kReactive,
                s.object_kinds[j] == RandomObjectKind::kReactive);
    }
    EXPECT_EQ(
        c.max_steps,
        std::min(options.step_cap,
                 static_cast<int>(std::ceil(s.global_path_length /
                                            options.nominal_speed / c.dt)) +
                     options.extra_steps));
    // Everything not drawn comes from the base configuration.
    EXPECT_EQ(c.camera.depth_sigma, base_.camera.depth_sigma);
    EXPECT_EQ(c.pose_sensors.gps_rate, base_.pose_sensors.gps_rate);
  }
  EXPECT_EQ(counts, (std::set<int>{0, 1, 2, 3}));
  EXPECT_EQ(kinds.size(), 4u);
}

TEST_F(RandomScenarioTest, ScenarioFileTextRoundTrips) {
  for (std::uint32_t seed : {3u, 11u, 12u}) {
    const sim::Scenario s = Generate(seed).scenario;
    const std::string text = ScenarioFileText(s);
    const sim::Scenario back = sim::ParseScenario(text, "/tmp/x.yaml");
    EXPECT_EQ(ScenarioFileText(back), text);
    EXPECT_EQ(back.map_path, map_path_);
    const sim::SimulatorConfig& a = s.config;
    const sim::SimulatorConfig& b = back.config;
    EXPECT_EQ(a.seed, b.seed);
    EXPECT_EQ(a.max_steps, b.max_steps);
    EXPECT_EQ(a.ego_start.x, b.ego_start.x);
    EXPECT_EQ(a.ego_start.theta, b.ego_start.theta);
    EXPECT_EQ(a.ego_goal.y, b.ego_goal.y);
    EXPECT_NEAR(a.camera.horizontal_fov, b.camera.horizontal_fov, 1e-12);
    EXPECT_LT((a.camera.T_body_camera.translation() -
               b.camera.T_body_camera.translation())
                  .norm(),
              1e-12);
    EXPECT_NEAR(a.camera.T_body_camera.rotation().angularDistance(
                    b.camera.T_body_camera.rotation()),
                0.0,
                1e-9);
    ASSERT_EQ(a.objects.size(), b.objects.size());
    for (size_t j = 0; j < a.objects.size(); ++j) {
      EXPECT_EQ(a.objects[j].behaviour, b.objects[j].behaviour);
      EXPECT_EQ(a.objects[j].speed, b.objects[j].speed);
      ASSERT_EQ(a.objects[j].waypoints.size(), b.objects[j].waypoints.size());
      EXPECT_EQ(a.objects[j].waypoints.back().x,
                b.objects[j].waypoints.back().x);
    }
  }
}

TEST_F(RandomScenarioTest, BadOptionsAndImpossibleRequestsFail) {
  RandomScenario r;
  std::string error;
  RandomScenarioOptions bad;
  bad.max_path_length = 1.0;  // < min
  EXPECT_FALSE(GenerateRandomScenario(
      map_, *esdf_, map_path_, 1, base_, bad, &r, &error));
  EXPECT_NE(error.find("out of range"), std::string::npos);
  RandomScenarioOptions impossible;
  impossible.min_path_length = 500.0;  // longer than the map allows
  impossible.max_path_length = 600.0;
  impossible.max_attempts = 5;
  EXPECT_FALSE(GenerateRandomScenario(
      map_, *esdf_, map_path_, 1, base_, impossible, &r, &error));
  EXPECT_NE(error.find("no start/goal pair"), std::string::npos) << error;
}

// The real maps (skipped when ../shared/data is absent).
TEST(RandomScenarioRealMaps, GeneratesValidScenarios) {
  const std::string shared = kSource + "/../shared/data/maps";
  std::vector<std::string> maps;
  for (const char* m :
       {"/nav2/warehouse.yaml", "/aws_small_warehouse/map.yaml"}) {
    if (std::filesystem::exists(shared + m)) maps.push_back(shared + m);
  }
  if (maps.empty()) GTEST_SKIP() << "no shared maps at " << shared;
  const sim::SimulatorConfig base = BaseConfig();
  for (const std::string& path : maps) {
    SCOPED_TRACE(path);
    const OccupancyGrid map = LoadOccupancyGrid(path);
    const Esdf esdf(map);
    for (std::uint32_t seed = 1; seed <= 4; ++seed) {
      RandomScenario r;
      std::string error;
      ASSERT_TRUE(
          GenerateRandomScenario(map, esdf, path, seed, base, {}, &r, &error))
          << error;
      EXPECT_NO_THROW(sim::ValidateScenario(r.scenario, map));
      const sim::SimulatorConfig& c = r.scenario.config;
      EXPECT_TRUE(Connected(map,
                            {c.ego_start.x, c.ego_start.y},
                            {c.ego_goal.x, c.ego_goal.y},
                            c.ego.radius - map.resolution));
    }
  }
}

}  // namespace
}  // namespace dynojepp

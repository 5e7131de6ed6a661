#include "dynojepp/sim/scenario.h"

#include <dirent.h>

#include <algorithm>
#include <string>
#include <vector>

#include "dynojepp/map/map_io.h"
#include "dynojepp/sim/collision.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "test/sim/test_grids.h"

namespace dynojepp {
namespace sim {
namespace {

using ::testing::HasSubstr;

std::vector<std::string> ScenarioFiles() {
  std::vector<std::string> files;
  const std::string dir = testing::ScenarioDir();
  DIR* d = opendir(dir.c_str());
  if (d == nullptr) return files;
  while (dirent* e = readdir(d)) {
    const std::string name = e->d_name;
    if (name.size() > 5 && name.substr(name.size() - 5) == ".yaml") {
      files.push_back(dir + "/" + name);
    }
  }
  closedir(d);
  std::sort(files.begin(), files.end());
  return files;
}

TEST(ScenarioTest, EveryScenarioFileParsesAndIsFree) {
  const std::vector<std::string> files = ScenarioFiles();
  // Table II's ten experiments plus experiment 3 with a reactive object.
  ASSERT_GE(files.size(), 11u);
  for (const char* name : {"exp01_static_boxes",
                           "exp02_static_aisle",
                           "exp03_head_on",
                           "exp03_reactive",
                           "exp04_crossing",
                           "exp05_overtaking",
                           "exp06_stopping",
                           "exp07_turn_into_aisle",
                           "exp08_two_objects",
                           "exp09_three_objects",
                           "exp10_wait_crossing"}) {
    EXPECT_NE(std::find(files.begin(),
                        files.end(),
                        testing::ScenarioDir() + "/" + name + ".yaml"),
              files.end())
        << name;
  }
  for (const std::string& path : files) {
    SCOPED_TRACE(path);
    OccupancyGrid map;
    Scenario s;
    ASSERT_NO_THROW(s = LoadScenario(path, &map));
    EXPECT_FALSE(s.name.empty());
    EXPECT_NE(path.find(s.name + ".yaml"), std::string::npos);
    const SimulatorConfig& c = s.config;
    EXPECT_FALSE(
        DiscHitsOccupied(map, c.ego_start.x, c.ego_start.y, c.ego.radius));
    EXPECT_FALSE(
        DiscHitsOccupied(map, c.ego_goal.x, c.ego_goal.y, c.ego.radius));
    EXPECT_GT(
        std::hypot(c.ego_goal.x - c.ego_start.x, c.ego_goal.y - c.ego_start.y),
        5.0);
    const bool is_static = path.find("exp01") != std::string::npos ||
                           path.find("exp02") != std::string::npos;
    EXPECT_EQ(c.objects.empty(), is_static);
  }
}

// exp03_reactive is a head-on encounter like exp03_head_on, with a reactive
// object, but in the narrower aisle A1 (see its file comment: in
// exp03_head_on's aisle cooperation has nothing to gain).
TEST(ScenarioTest, ReactiveVariantIsAHeadOnWithAReactiveObject) {
  OccupancyGrid map;
  const Scenario a =
      LoadScenario(testing::ScenarioDir() + "/exp03_head_on.yaml", &map);
  const Scenario b =
      LoadScenario(testing::ScenarioDir() + "/exp03_reactive.yaml", &map);
  ASSERT_EQ(a.config.objects.size(), 1u);
  ASSERT_EQ(b.config.objects.size(), 1u);
  EXPECT_EQ(a.config.objects[0].behaviour, ObjectBehaviour::kPath);
  EXPECT_EQ(b.config.objects[0].behaviour, ObjectBehaviour::kReactive);
  EXPECT_EQ(a.config.seed, b.config.seed);
  const ObjectSpec& o = b.config.objects[0];
  ASSERT_EQ(o.waypoints.size(), 2u);
  // Head-on: along the ego's line, in the opposite direction.
  EXPECT_NEAR(o.waypoints[0].y, b.config.ego_start.y, 1e-9);
  EXPECT_NEAR(o.waypoints[1].y, b.config.ego_start.y, 1e-9);
  EXPECT_GT(o.waypoints[0].x, b.config.ego_goal.x);
  EXPECT_LT(o.waypoints[1].x, b.config.ego_start.x);
}

const char* kValid = R"(name: t
map: ../maps/warehouse.yaml
seed: 4
max_steps: 100
ego_start: 2.8 7.1 0.0
ego_goal: 21.0 7.1 0.0
gps_rate: 2
object:
  id: 1
  behaviour: path
  radius: 0.3
  speed: 0.5
  waypoints: 20.0 7.3, 12.0 7.3 2.5, 4.0 7.3
)";

std::string Replace(std::string text,
                    const std::string& from,
                    const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

const std::string kPath = testing::ScenarioDir() + "/test_input.yaml";

TEST(ScenarioTest, ParsesAllFields) {
  const Scenario s = ParseScenario(kValid, kPath);
  EXPECT_EQ(s.config.seed, 4u);
  EXPECT_EQ(s.config.max_steps, 100);
  EXPECT_DOUBLE_EQ(s.config.pose_sensors.gps_rate, 2.0);
  ASSERT_EQ(s.config.objects.size(), 1u);
  const ObjectSpec& o = s.config.objects[0];
  ASSERT_EQ(o.waypoints.size(), 3u);
  EXPECT_DOUBLE_EQ(o.waypoints[1].x, 12.0);
  EXPECT_DOUBLE_EQ(o.waypoints[1].wait, 2.5);
  EXPECT_DOUBLE_EQ(o.waypoints[2].wait, 0.0);
  EXPECT_EQ(s.map_path, testing::ScenarioDir() + "/../maps/warehouse.yaml");
  EXPECT_NO_THROW(ValidateScenario(s, LoadOccupancyGrid(s.map_path)));
}

// The error text of parsing (and validating against the warehouse) `text`.
std::string ErrorOf(const std::string& text) {
  try {
    const Scenario s = ParseScenario(text, kPath);
    ValidateScenario(s, LoadOccupancyGrid(s.map_path));
  } catch (const ParseError& e) {
    return e.what();
  }
  return "";
}

struct BadCase {
  const char* what;
  std::string text;
  const char* expected;  // a substring of the error
};

TEST(ScenarioTest, MalformedInputsGiveClearErrors) {
  const std::string v = kValid;
  const std::vector<BadCase> cases = {
      {"missing field",
       Replace(v, "ego_goal: 21.0 7.1 0.0\n", ""),
       "test_input.yaml: missing field 'ego_goal'"},
      {"bad number",
       Replace(v, "max_steps: 100", "max_steps: 1o0"),
       "test_input.yaml:4: max_steps: expected an integer, got '1o0'"},
      {"bad pose",
       Replace(v, "ego_start: 2.8 7.1 0.0", "ego_start: 2.8 7.1"),
       "test_input.yaml:5: ego_start: expected 3 numbers, got 2"},
      {"unknown behaviour",
       Replace(v, "behaviour: path", "behaviour: teleport"),
       "test_input.yaml:10: behaviour: unknown behaviour 'teleport'"},
      {"unknown key",
       Replace(v, "gps_rate: 2", "gps_rat: 2"),
       "test_input.yaml:7: gps_rat: unknown key"},
      {"unknown object key",
       Replace(v, "  speed: 0.5", "  sped: 0.5"),
       "test_input.yaml:12: sped: unknown key in object"},
      {"duplicated key",
       Replace(v, "gps_rate: 2", "gps_rate: 2\nseed: 5"),
       "test_input.yaml:8: seed: duplicated field"},
      {"negative radius",
       Replace(v, "radius: 0.3", "radius: -0.3"),
       "test_input.yaml:11: radius: must be > 0, got -0.3"},
      {"negative wait",
       Replace(v, "12.0 7.3 2.5", "12.0 7.3 -1"),
       "test_input.yaml:13: waypoints: waypoint 1: negative wait"},
      {"bad waypoint",
       Replace(v, "12.0 7.3 2.5", "12.0"),
       "test_input.yaml:13: waypoints: waypoint 1: expected 'x y' or 'x y "
       "wait'"},
      {"object missing field",
       Replace(v, "  speed: 0.5\n", ""),
       "test_input.yaml:8: object: missing field 'speed'"},
      {"stray indentation",
       Replace(v, "gps_rate: 2", "  gps_rate: 2"),
       "test_input.yaml:7: gps_rate: unexpected indentation"},
      {"start in an obstacle",
       Replace(v, "ego_start: 2.8 7.1", "ego_start: 5.0 5.5"),
       "test_input.yaml:5: ego_start: (5, 5.5) is inside an obstacle"},
      {"start touching a box",
       Replace(v, "ego_start: 2.8 7.1", "ego_start: 6.9 6.8"),
       "test_input.yaml:5: ego_start: (6.9, 6.8) is inside an obstacle"},
      {"goal outside the map",
       Replace(v, "ego_goal: 21.0 7.1", "ego_goal: 25.0 7.1"),
       "test_input.yaml:6: ego_goal: (25, 7.1) is outside the map"},
      {"waypoint in a wall",
       Replace(v, "12.0 7.3 2.5", "5.0 8.7 2.5"),
       "test_input.yaml:13: waypoints: object 1 waypoint 1 (5, 8.7) is inside "
       "a wall"},
      {"segment through a shelf",
       Replace(v, "4.0 7.3\n", "4.0 10.3\n"),
       "test_input.yaml:13: waypoints: object 1: the segment from waypoint 1 "
       "to 2 "
       "passes through an obstacle"},
      {"duplicated object id",
       v + "object:\n  id: 1\n  behaviour: path\n  radius: 0.3\n  speed: 0.5\n"
           "  waypoints: 20 10.3, 3 10.3\n",
       "test_input.yaml:14: object: duplicated object id 1"},
      {"bad fov",
       Replace(v, "gps_rate: 2", "camera_hfov_deg: 190"),
       "test_input.yaml:7: camera_hfov_deg: must be in (0, 180) degrees"},
      {"route point in a shelf",
       Replace(v, "gps_rate: 2", "ego_route: 5.0 5.5, 20 7.1"),
       "test_input.yaml:7: ego_route point 0: (5, 5.5) is inside an obstacle"},
      {"route through a shelf",
       Replace(v, "gps_rate: 2", "ego_route: 5.0 7.1, 5.0 10.3"),
       "test_input.yaml:7: ego_route: the segment from point 0 to 1 passes "
       "through an obstacle"},
      {"not key value",
       Replace(v, "gps_rate: 2", "gps_rate 2"),
       "test_input.yaml:7: expected 'key: value'"},
      // Negative seeds would wrap around in the results CSV's sim_seed.
      {"negative seed",
       Replace(v, "seed: 4", "seed: -1"),
       "test_input.yaml:3: seed: must be >= 0"},
      // Finite but beyond kMaxScenarioValue (1e6): rejected while parsing.
      {"huge start",
       Replace(v, "ego_start: 2.8 7.1", "ego_start: 1e300 7.1"),
       "test_input.yaml:5: ego_start: 1e+300 is beyond the bound |value| <= "
       "1e6"},
      {"huge speed",
       Replace(v, "  speed: 0.5", "  speed: 2e6"),
       "test_input.yaml:12: speed: 2e+06 is beyond the bound"},
      {"huge waypoint",
       Replace(v, "12.0 7.3 2.5", "12.0 -1e300 2.5"),
       "test_input.yaml:13: waypoints: waypoint 1: -1e+300 is beyond the "
       "bound"},
      {"huge camera position",
       Replace(v, "gps_rate: 2", "camera_position: 0 0 1e7"),
       "test_input.yaml:7: camera_position: 1e+07 is beyond the bound"},
      {"huge landmark height",
       Replace(v, "gps_rate: 2", "landmark_heights: 0.5 1e300"),
       "test_input.yaml:7: landmark_heights: 1e+300 is beyond the bound"},
      {"fault frames that overflow",
       Replace(v,
               "gps_rate: 2",
               "fault:\n  kind: sensor_dropout\n  first_frame: 2147483000\n"
               "  frames: 1000"),
       "test_input.yaml:9: first_frame: must be <= 100000000"},
      {"huge odometry spike",
       Replace(v,
               "gps_rate: 2",
               "fault:\n  kind: odometry_spike\n  first_frame: 2\n"
               "  frames: 1\n  spike_translation: 1e300"),
       "test_input.yaml:11: spike_translation: 1e+300 is beyond the bound"},
  };
  for (const BadCase& c : cases) {
    EXPECT_THAT(ErrorOf(c.text), HasSubstr(c.expected)) << c.what;
  }
  EXPECT_EQ(ErrorOf(v), "");
}

TEST(ScenarioTest, MissingFilesAreParseErrors) {
  OccupancyGrid map;
  try {
    LoadScenario(testing::ScenarioDir() + "/no_such_scenario.yaml", &map);
    FAIL() << "no error";
  } catch (const ParseError& e) {
    EXPECT_THAT(e.what(), HasSubstr("no_such_scenario.yaml: cannot open file"));
  }
  const Scenario s = ParseScenario(
      Replace(kValid, "map: ../maps/warehouse.yaml", "map: nowhere.yaml"),
      kPath);
  EXPECT_THROW(LoadOccupancyGrid(s.map_path), ParseError);
}

}  // namespace
}  // namespace sim
}  // namespace dynojepp

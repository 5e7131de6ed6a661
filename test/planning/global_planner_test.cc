#include "dynojepp/planning/global_planner.h"

#include <cmath>
#include <limits>
#include <queue>
#include <random>

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

using ::testing::HasSubstr;

OccupancyGrid EmptyGrid(int width, int height) {
  OccupancyGrid g;
  g.resolution = 0.1;
  g.width = width;
  g.height = height;
  g.cells.assign(width * height, CellState::kFree);
  return g;
}

// Only occupied cells (and the outside) are lethal, no inflation.
GlobalPlannerOptions BareOptions(double resolution) {
  GlobalPlannerOptions o;
  o.robot_radius = 0.5 * resolution;
  o.inflation_radius = 0.0;
  return o;
}

TEST(GlobalPlannerTest, OpenSpaceGivesTheOctileDistance) {
  const OccupancyGrid g = EmptyGrid(40, 30);
  const Esdf esdf(g);
  const GlobalPlanner planner(&esdf, BareOptions(g.resolution));
  // Cell (2, 3) to cell (20, 33): 18 diagonal + 12 straight moves.
  const Eigen::Vector2d start(g.CellCenterX(3), g.CellCenterY(2));
  const Eigen::Vector2d goal(g.CellCenterX(33), g.CellCenterY(20));
  const GlobalPlanResult r = planner.Plan(start, goal);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_NEAR(r.cost, 0.1 * (18 * std::sqrt(2.0) + 12), 1e-9);
  EXPECT_NEAR(r.length, r.cost, 1e-9);
  EXPECT_EQ(r.path.front(), start);
  EXPECT_EQ(r.path.back(), goal);
}

TEST(GlobalPlannerTest, NoCornerCuttingAndAClearErrorWithoutAPath) {
  // A diagonal line of occupied cells from wall to wall: 8-connected moves
  // could slip between its cells diagonally, which is forbidden.
  OccupancyGrid g = EmptyGrid(20, 20);
  for (int i = 0; i < 20; ++i) g.At(i, i) = CellState::kOccupied;
  const Esdf esdf(g);
  const GlobalPlanner planner(&esdf, BareOptions(g.resolution));
  const GlobalPlanResult r =
      planner.Plan(Eigen::Vector2d(1.55, 0.25), Eigen::Vector2d(0.25, 1.55));
  EXPECT_FALSE(r.ok);
  EXPECT_THAT(r.message, HasSubstr("no path"));
  // With one cell of the diagonal removed, the path squeezes through it.
  g.At(10, 10) = CellState::kFree;
  const Esdf esdf2(g);
  const GlobalPlanner planner2(&esdf2, BareOptions(g.resolution));
  const GlobalPlanResult r2 =
      planner2.Plan(Eigen::Vector2d(1.55, 0.25), Eigen::Vector2d(0.25, 1.55));
  ASSERT_TRUE(r2.ok) << r2.message;
  for (const Eigen::Vector2d& p : r2.path) {
    EXPECT_FALSE(g.IsOccupiedAt(p.x(), p.y()));
  }
}

TEST(GlobalPlannerTest, InvalidStartOrGoalIsAnError) {
  OccupancyGrid g = EmptyGrid(20, 20);
  g.At(5, 5) = CellState::kOccupied;
  const Esdf esdf(g);
  GlobalPlannerOptions o;
  o.robot_radius = 0.25;
  const GlobalPlanner planner(&esdf, o);
  EXPECT_THAT(planner.Plan({0.55, 0.55}, {1.5, 1.5}).message,
              HasSubstr("start (0.55, 0.55) is not traversable"));
  EXPECT_THAT(planner.Plan({1.0, 1.0}, {5.0, 1.5}).message,
              HasSubstr("goal (5, 1.5) is outside the map"));
  EXPECT_THAT(planner.Plan({1.0, 1.0}, {NAN, 1.5}).message,
              HasSubstr("not finite"));
  EXPECT_FALSE(planner.Plan({1e300, 1.0}, {1.0, 1.0}).ok);
}

// An independent Dijkstra over the planner's cell costs (no heuristic) on
// random maps: A* must find paths of the same cost, clear of lethal cells.
double ReferenceDijkstra(const GlobalPlanner& planner,
                         int rows,
                         int cols,
                         int sr,
                         int sc,
                         int gr,
                         int gc,
                         double res) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> dist(rows * cols, inf);
  using E = std::pair<double, int>;
  std::priority_queue<E, std::vector<E>, std::greater<E>> q;
  dist[sr * cols + sc] = 0;
  q.push({0, sr * cols + sc});
  while (!q.empty()) {
    auto [d, idx] = q.top();
    q.pop();
    if (d > dist[idx]) continue;
    const int r = idx / cols, c = idx % cols;
    for (int dr = -1; dr <= 1; ++dr) {
      for (int dc = -1; dc <= 1; ++dc) {
        if (!dr && !dc) continue;
        const double cn = planner.CellCost(r + dr, c + dc);
        if (!std::isfinite(cn)) continue;
        if (dr && dc &&
            (!std::isfinite(planner.CellCost(r + dr, c)) ||
             !std::isfinite(planner.CellCost(r, c + dc)))) {
          continue;
        }
        const double step =
            res * std::hypot(dr, dc) * 0.5 * (planner.CellCost(r, c) + cn);
        const int n = (r + dr) * cols + c + dc;
        if (d + step < dist[n]) {
          dist[n] = d + step;
          q.push({dist[n], n});
        }
      }
    }
  }
  return dist[gr * cols + gc];
}

TEST(GlobalPlannerTest, OptimalAgainstAnIndependentDijkstra) {
  std::mt19937 rng(21);
  std::bernoulli_distribution occ(0.12);
  int solved = 0;
  for (int trial = 0; trial < 10; ++trial) {
    OccupancyGrid g = EmptyGrid(35, 25);
    for (auto& c : g.cells)
      c = occ(rng) ? CellState::kOccupied : CellState::kFree;
    g.At(2, 2) = g.At(22, 32) = CellState::kFree;
    const Esdf esdf(g);
    GlobalPlannerOptions o;
    o.robot_radius = 0.05;
    o.inflation_radius = 0.5;
    const GlobalPlanner planner(&esdf, o);
    const Eigen::Vector2d start(g.CellCenterX(2), g.CellCenterY(2));
    const Eigen::Vector2d goal(g.CellCenterX(32), g.CellCenterY(22));
    const GlobalPlanResult r = planner.Plan(start, goal);
    const double ref = ReferenceDijkstra(planner, 25, 35, 2, 2, 22, 32, 0.1);
    if (!std::isfinite(ref)) {
      EXPECT_FALSE(r.ok);
      continue;
    }
    ASSERT_TRUE(r.ok) << r.message;
    ++solved;
    EXPECT_NEAR(r.cost, ref, 1e-9);
    for (const Eigen::Vector2d& p : r.path) {
      EXPECT_GE(esdf.AtCell(g.CellRow(p.y()), g.CellCol(p.x())), 0.05);
    }
  }
  EXPECT_GE(solved, 5);
}

TEST(GlobalPlannerTest, InflationKeepsThePathAwayFromWalls) {
  // A 4 m wide corridor: with inflation the path keeps to the middle.
  OccupancyGrid g = EmptyGrid(100, 40);
  const Esdf esdf(g);
  GlobalPlannerOptions o;
  o.robot_radius = 0.3;
  o.inflation_radius = 2.0;
  const GlobalPlanner planner(&esdf, o);
  const GlobalPlanResult r = planner.Plan({0.5, 0.5}, {9.5, 0.5});
  ASSERT_TRUE(r.ok);
  double max_y = 0.0;
  for (const auto& p : r.path) max_y = std::max(max_y, p.y());
  EXPECT_GT(max_y, 1.0);
}

TEST(PathTest, ResampleAtFixedSpacing) {
  const std::vector<Eigen::Vector2d> path = {{0, 0}, {1, 0}, {1, 0}, {1, 2.05}};
  const std::vector<Eigen::Vector2d> s = ResamplePath(path, 0.25);
  ASSERT_EQ(s.size(), 14u);  // 0, 0.25, ..., 3.0, then the end at 3.05
  for (size_t i = 1; i + 1 < s.size(); ++i) {
    EXPECT_NEAR(ProjectOntoPath(path, s[i]).arc_length, 0.25 * i, 1e-12);
    EXPECT_NEAR(ProjectOntoPath(path, s[i]).distance, 0.0, 1e-12);
  }
  EXPECT_EQ(s.front(), path.front());
  EXPECT_EQ(s.back(), path.back());
  EXPECT_THROW(ResamplePath(path, 0.0), std::invalid_argument);
}

TEST(PathTest, CarrotIsTheLookaheadBeyondTheProjection) {
  const std::vector<Eigen::Vector2d> path = {{0, 0}, {2, 0}, {2, 2}};
  // Robot beside the first segment at x = 1.2: carrot 1.5 m further, 0.7 m
  // up the second segment, heading +y.
  LocalGoal goal = SelectLocalGoal(path, {1.2, -0.3}, 1.5);
  EXPECT_NEAR(goal.progress, 1.2, 1e-12);
  EXPECT_NEAR(goal.arc_length, 2.7, 1e-12);
  EXPECT_NEAR(goal.pose.x(), 2.0, 1e-12);
  EXPECT_NEAR(goal.pose.y(), 0.7, 1e-12);
  EXPECT_NEAR(goal.pose.z(), M_PI / 2, 1e-12);
  EXPECT_FALSE(goal.is_final);
  // Near the end the carrot is the end.
  goal = SelectLocalGoal(path, {2.1, 1.5}, 1.5);
  EXPECT_TRUE(goal.is_final);
  EXPECT_NEAR(goal.pose.y(), 2.0, 1e-12);

  // A path that comes back past its start: with progress tracking the
  // carrot does not jump to the returning leg.
  const std::vector<Eigen::Vector2d> loop = {
      {0, 0}, {5, 0}, {5, 0.4}, {0, 0.4}};
  double progress = 0.0;
  goal = SelectLocalGoal(loop, {0.5, 0.3}, 1.0, &progress);
  EXPECT_NEAR(progress, 0.5, 1e-12);
  EXPECT_NEAR(goal.pose.x(), 1.5, 1e-12);
  EXPECT_NEAR(goal.pose.y(), 0.0, 1e-12);
  // Without it, the nearest point is on the returning leg.
  EXPECT_GT(SelectLocalGoal(loop, {0.5, 0.3}, 1.0).progress, 5.0);
}

}  // namespace
}  // namespace dynojepp

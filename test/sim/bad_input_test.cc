// Poses outside the map and non-finite input to the simulator's geometry:
// a start far outside the map, or NaN, is a static collision from frame 0
// (never a run through nowhere), and the collision and ray-cast primitives
// agree with brute force there. (Malformed scenario files:
// scenario_test.cc; commands with NaN: simulator_test.cc.)
#include <cmath>
#include <limits>
#include <random>

#include "dynojepp/sim/collision.h"
#include "dynojepp/sim/ray_cast.h"
#include "dynojepp/sim/scenario.h"
#include "dynojepp/sim/simulator.h"
#include "gtest/gtest.h"
#include "test/sim/test_grids.h"

namespace dynojepp {
namespace sim {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// An independent statement of DiscHitsOccupied: the closest point of the
// disc's centre to every occupied cell, to a ring of out-of-map cells and to
// the out-of-map region as a whole.
bool ReferenceDiscHits(const OccupancyGrid& g, double x, double y, double r) {
  const double x0 = g.origin_x;
  const double y0 = g.origin_y;
  const double x1 = x0 + g.width * g.resolution;
  const double y1 = y0 + g.height * g.resolution;
  // Distance from the centre to the outside of the map rectangle.
  const bool inside = x >= x0 && x < x1 && y >= y0 && y < y1;
  if (!inside) return r > 0.0;
  const double to_outside = std::min({x - x0, x1 - x, y - y0, y1 - y});
  if (to_outside < r) return true;
  for (int row = 0; row < g.height; ++row) {
    for (int col = 0; col < g.width; ++col) {
      if (g.At(row, col) != CellState::kOccupied) continue;
      if (DistanceToCell(g, row, col, x, y) < r) return true;
    }
  }
  return false;
}

TEST(SimBadInput, DiscChecksMatchBruteForceInsideAndFarOutside) {
  const OccupancyGrid g = testing::RandomGrid(30, 20, 0.1, 0.05, 7, -1.0, 2.0);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ux(-1.5, 2.5);
  std::uniform_real_distribution<double> uy(1.5, 4.5);
  std::uniform_real_distribution<double> ur(0.01, 0.4);
  for (int i = 0; i < 2000; ++i) {
    const double x = ux(rng);
    const double y = uy(rng);
    const double r = ur(rng);
    ASSERT_EQ(DiscHitsOccupied(g, x, y, r), ReferenceDiscHits(g, x, y, r))
        << x << " " << y << " " << r;
  }
  for (double far : {-1e300, -1e9, 1e9, 1e300}) {
    EXPECT_TRUE(DiscHitsOccupied(g, far, 3.0, 0.3)) << far;
    EXPECT_TRUE(DiscHitsOccupied(g, 0.5, far, 0.3)) << far;
  }
  EXPECT_TRUE(DiscHitsOccupied(g, kNaN, 3.0, 0.3));
  EXPECT_TRUE(DiscHitsOccupied(g, 0.5, 3.0, kNaN));
  // Huge radius: a hit (the map's outside is in it), and quickly.
  EXPECT_TRUE(DiscHitsOccupied(g, 0.5, 3.0, 1e12));
}

TEST(SimBadInput, RaysFromOutsideTheMapAreBlocked) {
  const OccupancyGrid g = testing::EmptyGrid(30, 20, 0.1);
  const Eigen::Vector2d inside(1.0, 1.0);
  EXPECT_FALSE(SegmentBlockedByMap(g, inside, {2.0, 1.5}, 0.0));
  for (const Eigen::Vector2d& a : {Eigen::Vector2d(1e300, 1.0),
                                   Eigen::Vector2d(-1e300, -1e300),
                                   Eigen::Vector2d(kNaN, 1.0),
                                   Eigen::Vector2d(-0.5, 1.0)}) {
    EXPECT_TRUE(SegmentBlockedByMap(g, a, inside, 0.0)) << a.transpose();
  }
  // Towards a far or non-finite end: leaves the map, blocked (or, for NaN,
  // a zero-length ray: not blocked); it terminates either way.
  EXPECT_TRUE(SegmentBlockedByMap(g, inside, {1e300, 1.0}, 0.0));
  EXPECT_TRUE(SegmentBlockedByMap(
      g, inside, {std::numeric_limits<double>::infinity(), 1.0}, 0.0));
  EXPECT_FALSE(SegmentBlockedByMap(g, inside, {kNaN, 1.0}, 0.0));
}

// The simulator from a start outside the map: a static collision at frame
// 0, and Step() does nothing (no run from nowhere, no NaN ground truth).
TEST(SimBadInput, StartOutsideTheMapIsAStaticCollisionAtOnce) {
  OccupancyGrid map;
  const Scenario s =
      LoadScenario(testing::ScenarioDir() + "/exp02_static_aisle.yaml", &map);
  for (const double x : {-5.0, 1e300, kNaN}) {
    SCOPED_TRACE(x);
    SimulatorConfig c = s.config;
    c.ego_start.x = x;
    Simulator sim(c, map);
    EXPECT_EQ(sim.status(), EpisodeStatus::kStaticCollision);
    EXPECT_EQ(sim.Step(EgoCommand::Velocity(0.5, 0.0)),
              EpisodeStatus::kStaticCollision);
    EXPECT_EQ(sim.k(), 0);
  }
}

}  // namespace
}  // namespace sim
}  // namespace dynojepp

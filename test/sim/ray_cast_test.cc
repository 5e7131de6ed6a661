#include "dynojepp/sim/ray_cast.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "gtest/gtest.h"
#include "test/sim/test_grids.h"

namespace dynojepp {
namespace sim {
namespace {

using testing::EmptyGrid;
using testing::RandomGrid;

// Brute force: clip the segment (parameter [0, t_end]) against the square of
// every occupied cell (and the outside of the map) with Liang-Barsky; a
// positive-length overlap with a square's interior blocks it.
bool ClipsSquare(const Eigen::Vector2d& a,
                 const Eigen::Vector2d& d,
                 double t_end,
                 double x0,
                 double x1,
                 double y0,
                 double y1) {
  double t0 = 0.0;
  double t1 = t_end;
  const double p[4] = {-d.x(), d.x(), -d.y(), d.y()};
  const double q[4] = {a.x() - x0, x1 - a.x(), a.y() - y0, y1 - a.y()};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0.0) {
      if (q[i] <= 0.0) return false;
      continue;
    }
    const double t = q[i] / p[i];
    if (p[i] < 0.0) {
      t0 = std::max(t0, t);
    } else {
      t1 = std::min(t1, t);
    }
  }
  return t1 - t0 > 1e-12;
}

bool BruteForceBlocked(const OccupancyGrid& g,
                       const Eigen::Vector2d& a,
                       const Eigen::Vector2d& b,
                       double margin) {
  const Eigen::Vector2d d = b - a;
  const double t_end = 1.0 - margin / d.norm();
  for (int r = -1; r <= g.height; ++r) {
    for (int c = -1; c <= g.width; ++c) {
      if (!g.IsOccupied(r, c)) continue;
      double x0 = g.origin_x + c * g.resolution;
      double x1 = x0 + g.resolution;
      double y0 = g.origin_y + r * g.resolution;
      double y1 = y0 + g.resolution;
      // The ring of outside cells stands for the whole outside.
      if (c == -1) x0 = -1e9;
      if (c == g.width) x1 = 1e9;
      if (r == -1) y0 = -1e9;
      if (r == g.height) y1 = 1e9;
      if (ClipsSquare(a, d, t_end, x0, x1, y0, y1)) return true;
    }
  }
  return false;
}

TEST(RayCastTest, SegmentBlockedMatchesBruteForceClipping) {
  const OccupancyGrid g = RandomGrid(30, 24, 0.1, 0.08, 5, 1.0, -0.5);
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> ux(1.0, 4.0);
  std::uniform_real_distribution<double> uy(-0.5, 1.9);
  int blocked = 0;
  int clear = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const Eigen::Vector2d a(ux(rng), uy(rng));
    const Eigen::Vector2d b(ux(rng), uy(rng));
    if ((b - a).norm() < 1e-3) continue;
    const bool fast = SegmentBlockedByMap(g, a, b, 1e-6);
    const bool brute = BruteForceBlocked(g, a, b, 1e-6);
    EXPECT_EQ(fast, brute) << a.transpose() << " -> " << b.transpose();
    (brute ? blocked : clear)++;
  }
  EXPECT_GT(blocked, 300);
  EXPECT_GT(clear, 300);
}

TEST(RayCastTest, AxisAlignedAndOutsideSegments) {
  OccupancyGrid g = EmptyGrid(10, 10, 1.0);
  g.At(5, 5) = CellState::kOccupied;  // [5, 6] x [5, 6]
  const Eigen::Vector2d a(0.5, 5.5);
  EXPECT_TRUE(SegmentBlockedByMap(g, a, Eigen::Vector2d(9.5, 5.5), 0.0));
  // Up to the face: visible with a margin, not if it reaches into the cell.
  EXPECT_FALSE(SegmentBlockedByMap(g, a, Eigen::Vector2d(5.0, 5.5), 1e-6));
  EXPECT_TRUE(SegmentBlockedByMap(g, a, Eigen::Vector2d(5.1, 5.5), 1e-6));
  // From behind, the face point is hidden.
  EXPECT_TRUE(SegmentBlockedByMap(
      g, Eigen::Vector2d(8.5, 5.5), Eigen::Vector2d(5.0, 5.5), 1e-6));
  // Through a corner diagonally, touching no interior.
  EXPECT_FALSE(SegmentBlockedByMap(
      g, Eigen::Vector2d(4.5, 6.5), Eigen::Vector2d(3.5, 7.5), 0.0));
  // Leaving the map.
  EXPECT_TRUE(SegmentBlockedByMap(g, a, Eigen::Vector2d(-0.5, 5.5), 0.0));
  // Starting inside an occupied cell.
  EXPECT_TRUE(SegmentBlockedByMap(
      g, Eigen::Vector2d(5.5, 5.5), Eigen::Vector2d(5.6, 5.6), 0.0));
}

TEST(RayCastTest, SegmentDiscInterval) {
  double t0 = 0.0;
  double t1 = 0.0;
  ASSERT_TRUE(SegmentDiscInterval(Eigen::Vector2d(0, 0),
                                  Eigen::Vector2d(4, 0),
                                  Eigen::Vector2d(2, 0),
                                  1.0,
                                  &t0,
                                  &t1));
  EXPECT_DOUBLE_EQ(t0, 0.25);
  EXPECT_DOUBLE_EQ(t1, 0.75);
  EXPECT_FALSE(SegmentDiscInterval(Eigen::Vector2d(0, 2),
                                   Eigen::Vector2d(4, 2),
                                   Eigen::Vector2d(2, 0),
                                   1.0,
                                   &t0,
                                   &t1));
  EXPECT_FALSE(SegmentDiscInterval(Eigen::Vector2d(0, 0),
                                   Eigen::Vector2d(0.5, 0),
                                   Eigen::Vector2d(2, 0),
                                   1.0,
                                   &t0,
                                   &t1));
}

TEST(RayCastTest, CylinderRespectsHeight) {
  const Eigen::Vector2d c(2, 0);
  // Level segment through the body at z = 0.5.
  EXPECT_TRUE(SegmentHitsCylinder(Eigen::Vector3d(0, 0, 0.5),
                                  Eigen::Vector3d(4, 0, 0.5),
                                  c,
                                  0.5,
                                  0.0,
                                  1.0,
                                  1e-6));
  // Passing over the top.
  EXPECT_FALSE(SegmentHitsCylinder(Eigen::Vector3d(0, 0, 1.5),
                                   Eigen::Vector3d(4, 0, 1.2),
                                   c,
                                   0.5,
                                   0.0,
                                   1.0,
                                   1e-6));
  // Ending on the near surface: not occluded by its own body.
  EXPECT_FALSE(SegmentHitsCylinder(Eigen::Vector3d(0, 0, 0.5),
                                   Eigen::Vector3d(1.5, 0, 0.5),
                                   c,
                                   0.5,
                                   0.0,
                                   1.0,
                                   1e-6));
  // Ending on the far surface: occluded.
  EXPECT_TRUE(SegmentHitsCylinder(Eigen::Vector3d(0, 0, 0.5),
                                  Eigen::Vector3d(2.5, 0, 0.5),
                                  c,
                                  0.5,
                                  0.0,
                                  1.0,
                                  1e-6));
  // Descending into the top face region from above.
  EXPECT_TRUE(SegmentHitsCylinder(Eigen::Vector3d(0, 0, 2.0),
                                  Eigen::Vector3d(4, 0, 0.0),
                                  c,
                                  0.5,
                                  0.0,
                                  1.0,
                                  1e-6));
}

}  // namespace
}  // namespace sim
}  // namespace dynojepp

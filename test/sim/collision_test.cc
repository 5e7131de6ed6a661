#include "dynojepp/sim/collision.h"

#include <cmath>
#include <random>

#include "gtest/gtest.h"
#include "test/sim/test_grids.h"

namespace dynojepp {
namespace sim {
namespace {

using testing::EmptyGrid;
using testing::RandomGrid;

// Brute force: sample the disc on a fine polar+square lattice and report
// whether any sample lies in an occupied (or outside) cell, and the smallest
// |centre - sample| among the hits.
bool SampledHit(
    const OccupancyGrid& g, double x, double y, double r, double step) {
  for (double dx = -r; dx <= r; dx += step) {
    for (double dy = -r; dy <= r; dy += step) {
      if (dx * dx + dy * dy >= r * r) continue;
      if (g.IsOccupiedAt(x + dx, y + dy)) return true;
    }
  }
  // The boundary circle too (thin overlaps near the rim).
  for (int i = 0; i < 720; ++i) {
    const double a = 2 * M_PI * i / 720;
    if (g.IsOccupiedAt(x + 0.999999 * r * std::cos(a),
                       y + 0.999999 * r * std::sin(a))) {
      return true;
    }
  }
  return false;
}

TEST(CollisionTest, DiscVsGridAgreesWithSampling) {
  const OccupancyGrid g = RandomGrid(40, 30, 0.05, 0.04, 3, -0.5, 0.25);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> ux(-0.5, 1.5);
  std::uniform_real_distribution<double> uy(0.25, 1.75);
  std::uniform_real_distribution<double> ur(0.02, 0.3);
  const double step = 0.002;
  int hits = 0;
  int misses = 0;
  for (int trial = 0; trial < 600; ++trial) {
    const double x = ux(rng);
    const double y = uy(rng);
    const double r = ur(rng);
    const bool exact = DiscHitsOccupied(g, x, y, r);
    const bool sampled = SampledHit(g, x, y, r, step);
    // A sampled hit is a real overlap.
    if (sampled) {
      EXPECT_TRUE(exact) << x << " " << y << " " << r;
    }
    // An exact hit the samples miss must be a sliver thinner than the step.
    if (exact && !sampled) {
      const double d = DistanceToOccupied(g, x, y, r + 0.1);
      EXPECT_GT(d, r - 2 * step) << x << " " << y << " " << r;
    }
    (exact ? hits : misses)++;
  }
  // Both outcomes are exercised.
  EXPECT_GT(hits, 100);
  EXPECT_GT(misses, 100);
}

TEST(CollisionTest, ExactAtCellBoundary) {
  // Dyadic numbers so that the boundary cases are exact in floating point.
  OccupancyGrid g = EmptyGrid(16, 16, 0.25);
  g.At(4, 4) = CellState::kOccupied;  // square [1.0, 1.25] x [1.0, 1.25]
  // Face at x = 1.0: a disc centred at x = 0.75 reaches it with r > 0.25.
  EXPECT_FALSE(DiscHitsOccupied(g, 0.75, 1.125, 0.25));
  EXPECT_TRUE(DiscHitsOccupied(g, 0.75, 1.125, 0.25 + 1e-9));
  // Corner at (1.25, 1.25): distance from (1.75, 1.75) is sqrt(0.5).
  EXPECT_FALSE(DiscHitsOccupied(g, 1.75, 1.75, std::sqrt(0.5) - 1e-9));
  EXPECT_TRUE(DiscHitsOccupied(g, 1.75, 1.75, std::sqrt(0.5) + 1e-9));
  // Inside the cell.
  EXPECT_TRUE(DiscHitsOccupied(g, 1.125, 1.125, 0.01));
  EXPECT_DOUBLE_EQ(DistanceToCell(g, 4, 4, 1.75, 1.75), std::sqrt(0.5));
  EXPECT_DOUBLE_EQ(DistanceToOccupied(g, 1.125, 1.75, 0.9), 0.5);
}

TEST(CollisionTest, OutsideTheMapIsOccupied) {
  const OccupancyGrid g = EmptyGrid(20, 20, 0.1);  // [0, 2] x [0, 2]
  EXPECT_FALSE(DiscHitsOccupied(g, 1.0, 1.0, 0.5));
  EXPECT_TRUE(DiscHitsOccupied(g, 0.2, 1.0, 0.25));
  EXPECT_TRUE(DiscHitsOccupied(g, 1.0, 1.9, 0.15));
  EXPECT_NEAR(DistanceToOccupied(g, 0.3, 1.0, 1.0), 0.3, 1e-12);
}

TEST(CollisionTest, DiscsOverlap) {
  EXPECT_TRUE(DiscsOverlap(0, 0, 0.3, 0.59, 0, 0.3));
  EXPECT_FALSE(DiscsOverlap(0, 0, 0.3, 0.61, 0, 0.3));
  EXPECT_FALSE(DiscsOverlap(0, 0, 0.25, 0.5, 0, 0.25));  // touching
}

}  // namespace
}  // namespace sim
}  // namespace dynojepp

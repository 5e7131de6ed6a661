#include "dynojepp/map/esdf.h"

#include <cmath>
#include <limits>
#include <random>

#include "gtest/gtest.h"

namespace dynojepp {
namespace {

OccupancyGrid RandomGrid(int width, int height, double p_occ, unsigned seed) {
  std::mt19937 rng(seed);
  std::bernoulli_distribution occ(p_occ);
  OccupancyGrid g;
  g.width = width;
  g.height = height;
  g.resolution = 0.05;
  g.origin_x = -1.3;
  g.origin_y = 0.7;
  g.cells.resize(width * height);
  for (auto& c : g.cells)
    c = occ(rng) ? CellState::kOccupied : CellState::kFree;
  return g;
}

// Brute force: centre-to-centre distance to the nearest cell of the other
// state, where every cell outside the map is occupied.
double BruteForceSigned(const OccupancyGrid& g, int r, int c) {
  const bool occupied = g.At(r, c) != CellState::kFree;
  double best = std::numeric_limits<double>::infinity();
  for (int rr = 0; rr < g.height; ++rr) {
    for (int cc = 0; cc < g.width; ++cc) {
      const bool o = g.At(rr, cc) != CellState::kFree;
      if (o != occupied) best = std::min(best, std::hypot(rr - r, cc - c));
    }
  }
  if (!occupied) {
    // The nearest outside cell is straight across the nearest map edge.
    best = std::min<double>(
        best,
        std::min(std::min(r + 1, g.height - r), std::min(c + 1, g.width - c)));
    return g.resolution * best;
  }
  return -g.resolution * best;
}

class EsdfExactTest : public ::testing::TestWithParam<double> {};

TEST_P(EsdfExactTest, CellCentresMatchBruteForce) {
  const OccupancyGrid g = RandomGrid(37, 29, GetParam(), 11);
  const Esdf esdf(g);
  for (int r = 0; r < g.height; ++r) {
    for (int c = 0; c < g.width; ++c) {
      const double expected = BruteForceSigned(g, r, c);
      ASSERT_NEAR(esdf.AtCell(r, c), expected, 1e-5) << r << "," << c;
      // The interpolant passes through the cell centres.
      ASSERT_NEAR(
          esdf.Sample(g.CellCenterX(c), g.CellCenterY(r)), expected, 1e-5);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Densities,
                         EsdfExactTest,
                         ::testing::Values(0.02, 0.1, 0.4, 0.8));

TEST(EsdfTest, UnknownCellsFollowTheOption) {
  OccupancyGrid g = RandomGrid(9, 9, 0.0, 1);
  g.At(4, 4) = CellState::kUnknown;
  EsdfOptions options;
  options.unknown_is_occupied = true;
  EXPECT_LT(Esdf(g, options).AtCell(4, 4), 0.0);
  options.unknown_is_occupied = false;
  EXPECT_GT(Esdf(g, options).AtCell(4, 4), 0.0);
}

TEST(EsdfTest, OutsideTheMapIsOccupiedAndTheGradientPointsBack) {
  const OccupancyGrid g = RandomGrid(20, 20, 0.0, 1);
  const Esdf esdf(g);
  const double x_min = g.origin_x;
  const double y_mid = g.origin_y + 0.5;
  Eigen::Vector2d grad;
  // Just outside, far outside (beyond the padding) and well inside.
  EXPECT_LT(esdf.Evaluate(x_min - 0.01, y_mid, &grad), 0.0);
  EXPECT_GT(grad.x(), 0.0);
  const double far = esdf.Evaluate(x_min - 5.0, y_mid, &grad);
  EXPECT_LT(far, -4.5);
  EXPECT_NEAR(grad.x(), 1.0, 1e-9);
  EXPECT_GT(esdf.Evaluate(x_min + 0.3, y_mid, &grad), 0.2);
  // A straight wall: between two free centres the field is linear in x.
  // (Column 1.5 lies between centres reading 2 and 3 cells.)
  EXPECT_NEAR(esdf.Sample(x_min + 0.1, y_mid), 0.125, 1e-9);
}

TEST(EsdfTest, GradientMatchesCentralDifferences) {
  const OccupancyGrid g = RandomGrid(40, 30, 0.05, 3);
  const Esdf esdf(g);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ux(g.origin_x - 0.3,
                                            g.origin_x + 40 * 0.05 + 0.3);
  std::uniform_real_distribution<double> uy(g.origin_y - 0.3,
                                            g.origin_y + 30 * 0.05 + 0.3);
  for (int i = 0; i < 500; ++i) {
    const double x = ux(rng);
    const double y = uy(rng);
    Eigen::Vector2d grad;
    const double d = esdf.Evaluate(x, y, &grad);
    EXPECT_NEAR(d, esdf.Sample(x, y), 1e-12);
    const double h = 1e-7;
    const double gx = (esdf.Sample(x + h, y) - esdf.Sample(x - h, y)) / (2 * h);
    const double gy = (esdf.Sample(x, y + h) - esdf.Sample(x, y - h)) / (2 * h);
    EXPECT_NEAR(grad.x(), gx, 1e-5) << x << "," << y;
    EXPECT_NEAR(grad.y(), gy, 1e-5) << x << "," << y;
  }
}

TEST(EsdfTest, RejectsInvalidGrids) {
  OccupancyGrid g;
  EXPECT_THROW(Esdf{g}, std::invalid_argument);
  g = RandomGrid(3, 3, 0.5, 1);
  g.resolution = 0.0;
  EXPECT_THROW(Esdf{g}, std::invalid_argument);
}

}  // namespace
}  // namespace dynojepp

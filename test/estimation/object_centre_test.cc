#include "dynojepp/estimation/object_centre.h"

#include <cmath>
#include <random>
#include <vector>

#include "Eigen/Dense"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

using ::testing::HasSubstr;

struct Arc {
  std::vector<Eigen::Vector2d> points;
  std::vector<Eigen::Vector2d> views;
  std::vector<double> angles;  // true angle of each point on the circle
};

// `n` points over an arc of `extent` rad of the circle (c, r), centred on
// the direction `facing` (the side the sensor looks at), with isotropic
// Gaussian noise sigma. Each point is seen from 4 m out along its own radial
// direction (for arcs > 180 deg the object turned in front of the sensor).
Arc MakeArc(const Eigen::Vector2d& c,
            double r,
            double extent,
            double facing,
            int n,
            double sigma,
            std::mt19937* rng) {
  std::normal_distribution<double> noise(0.0, sigma);
  Arc arc;
  for (int i = 0; i < n; ++i) {
    const double t = extent >= 2 * M_PI
                         ? 2 * M_PI * i / n
                         : -0.5 * extent + extent * i / std::max(n - 1, 1);
    const double a = facing + t;
    const Eigen::Vector2d u(std::cos(a), std::sin(a));
    arc.points.push_back(c + r * u + Eigen::Vector2d(noise(*rng), noise(*rng)));
    arc.views.push_back(c + 4.0 * u);
    arc.angles.push_back(a);
  }
  return arc;
}

// Independent reference: the linearised (Cramer-Rao) covariance of the
// centre of a least-squares circle fit at the truth, sigma^2 (J^T J)^{-1},
// J_i = [-u_i^T, -1] (radius unknown) or -u_i^T (known).
double CentreStd(const std::vector<double>& angles,
                 double sigma,
                 bool fit_radius) {
  const int dim = fit_radius ? 3 : 2;
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(dim, dim);
  for (double a : angles) {
    Eigen::VectorXd J(dim);
    J[0] = -std::cos(a);
    J[1] = -std::sin(a);
    if (fit_radius) J[2] = -1.0;
    F += J * J.transpose();
  }
  const Eigen::MatrixXd cov = sigma * sigma * F.inverse().topLeftCorner(2, 2);
  return std::sqrt(
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(cov).eigenvalues()[1]);
}

Eigen::Vector2d Centroid(const std::vector<Eigen::Vector2d>& p) {
  Eigen::Vector2d m = Eigen::Vector2d::Zero();
  for (const auto& q : p) m += q;
  return m / static_cast<double>(p.size());
}

struct ArcCase {
  double extent_deg;
  double sigma;
};

class ArcTest : public ::testing::TestWithParam<ArcCase> {};

// Known radius: the centre is within 4 standard deviations of the fit's
// linearised covariance (plus, if the flat-face model was chosen, its bias:
// the centroid of an arc of half-angle a lies r sin(a)/a from the centre,
// so centroid + r n is r (1 - sin(a)/a) short). For arcs >= 90 deg at
// sigma <= 5 cm the circle model must win, and for arcs <= 180 deg the
// first-view centroid (what L_e was) would fail the same bound.
TEST_P(ArcTest, KnownRadiusCentreWithinTheNoiseBound) {
  const ArcCase& p = GetParam();
  const double r = 0.45;
  const double extent = p.extent_deg * M_PI / 180.0;
  const int n = 200;
  std::mt19937 rng(1000 + static_cast<int>(p.extent_deg) +
                   static_cast<int>(1000 * p.sigma));
  std::uniform_real_distribution<double> uni(-5.0, 5.0);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::Vector2d c(uni(rng), uni(rng));
    const double facing = uni(rng);
    const Arc arc = MakeArc(c, r, extent, facing, n, p.sigma, &rng);
    ObjectCentreOptions options;
    options.radius = r;
    const Result<ObjectCentreEstimate> e =
        EstimateObjectCentre(arc.points, arc.views, options);
    ASSERT_TRUE(e.ok()) << e.message();
    const double half = 0.5 * std::min(extent, 2 * M_PI);
    const double flat_bias = r * (1.0 - std::sin(half) / half);
    const double std_c = CentreStd(arc.angles, p.sigma, false);
    const double tol =
        4.0 * std_c +
        (e->model == ObjectCentreModel::kFlatFace ? flat_bias : 0.0) + 1e-9;
    const double err = (e->centre - c).norm();
    EXPECT_LT(err, tol) << "extent " << p.extent_deg << " deg, sigma "
                        << p.sigma << ", trial " << trial << ", model "
                        << ObjectCentreModelName(e->model);
    EXPECT_EQ(e->num_points, n);
    EXPECT_NEAR(e->radius, r, 0.0);
    if (p.extent_deg >= 90 && p.sigma <= 0.05) {
      EXPECT_EQ(e->model, ObjectCentreModel::kCircle)
          << "extent " << p.extent_deg << " sigma " << p.sigma;
      EXPECT_FALSE(e->degenerate);
      // The residual RMS estimates the noise (2D noise, 1D residual).
      EXPECT_NEAR(e->rms, p.sigma, 0.3 * p.sigma);
    }
    if (p.extent_deg <= 180) {
      EXPECT_GT((Centroid(arc.points) - c).norm(), tol)
          << "the bound would not catch the centroid";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Arcs,
                         ArcTest,
                         ::testing::Values(ArcCase{20, 0.01},
                                           ArcCase{20, 0.1},
                                           ArcCase{45, 0.01},
                                           ArcCase{45, 0.05},
                                           ArcCase{90, 0.01},
                                           ArcCase{90, 0.05},
                                           ArcCase{90, 0.1},
                                           ArcCase{180, 0.01},
                                           ArcCase{180, 0.05},
                                           ArcCase{180, 0.1},
                                           ArcCase{270, 0.05},
                                           ArcCase{360, 0.01},
                                           ArcCase{360, 0.1}));

// Unknown radius: centre and radius within 4 standard deviations of the
// three-parameter fit's linearised covariance.
TEST(ObjectCentre, UnknownRadiusIsFitted) {
  std::mt19937 rng(7);
  for (double extent_deg : {120.0, 180.0, 270.0, 360.0}) {
    const double r = 0.35, sigma = 0.01;
    const Eigen::Vector2d c(1.0, -2.0);
    const Arc arc =
        MakeArc(c, r, extent_deg * M_PI / 180, 0.3, 150, sigma, &rng);
    const Result<ObjectCentreEstimate> e =
        EstimateObjectCentre(arc.points, arc.views);
    ASSERT_TRUE(e.ok()) << e.message();
    EXPECT_EQ(e->model, ObjectCentreModel::kCircle) << extent_deg;
    EXPECT_TRUE(e->radius_fitted);
    const double tol = 4.0 * CentreStd(arc.angles, sigma, true);
    EXPECT_LT((e->centre - c).norm(), tol) << extent_deg;
    // The radius' std is at most the centre's worst direction's here
    // (symmetric arcs); 4 sigma of it.
    EXPECT_NEAR(e->radius, r, tol) << extent_deg;
  }
}

// A fitted radius beyond max_radius is clamped (the fit is redone with the
// bound), never returned.
TEST(ObjectCentre, FittedRadiusStaysWithinItsBounds) {
  std::mt19937 rng(8);
  const Arc arc =
      MakeArc(Eigen::Vector2d(0, 0), 5.0, 0.6, 0.0, 100, 0.001, &rng);
  ObjectCentreOptions options;
  options.max_radius = 2.0;
  const Result<ObjectCentreEstimate> e =
      EstimateObjectCentre(arc.points, arc.views, options);
  ASSERT_TRUE(e.ok()) << e.message();
  EXPECT_LE(e->radius, 2.0 + 1e-12);
  EXPECT_GE(e->radius, options.min_radius);
}

// A flat face (collinear points): the centre is behind the face, away from
// the sensor, r along its normal, whichever side the sensor is on.
TEST(ObjectCentre, FlatFaceCentreIsRadiusBehindTheFace) {
  const double r = 0.45;
  for (double side : {1.0, -1.0}) {
    for (double sigma : {0.0, 0.01}) {
      std::mt19937 rng(9);
      std::normal_distribution<double> noise(0.0, sigma > 0 ? sigma : 1.0);
      // The face: x in [-0.3, 0.3] on the line y = 2, rotated by 0.4 rad.
      const Eigen::Rotation2Dd R(0.4);
      const Eigen::Vector2d o(3.0, 1.0);
      std::vector<Eigen::Vector2d> points;
      const int n = 100;
      double sum_x2 = 0.0;
      for (int i = 0; i < n; ++i) {
        const double x = -0.3 + 0.6 * i / (n - 1);
        sum_x2 += x * x;
        const double dy = sigma > 0 ? noise(rng) : 0.0;
        const double dx = sigma > 0 ? noise(rng) : 0.0;
        points.push_back(o + R * Eigen::Vector2d(x + dx, 2.0 + dy));
      }
      const Eigen::Vector2d sensor =
          o + R * Eigen::Vector2d(0.1, 2.0 - side * 3.0);
      const Eigen::Vector2d truth =
          o + R * Eigen::Vector2d(0.0, 2.0 + side * r);
      ObjectCentreOptions options;
      options.radius = r;
      const Result<ObjectCentreEstimate> e =
          EstimateObjectCentre(points, {sensor}, options);
      ASSERT_TRUE(e.ok()) << e.message();
      EXPECT_EQ(e->model, ObjectCentreModel::kFlatFace)
          << "side " << side << " sigma " << sigma;
      EXPECT_TRUE(e->degenerate);
      // Centroid noise sigma/sqrt(n) per axis, plus r times the normal's
      // tilt, std sigma / sqrt(sum x^2); 4 sigma of both.
      const double tol =
          4.0 * (sigma / std::sqrt(n) + r * sigma / std::sqrt(sum_x2)) + 1e-9;
      EXPECT_LT((e->centre - truth).norm(), tol)
          << "side " << side << " sigma " << sigma;
    }
  }
}

TEST(ObjectCentre, FewerThanThreePointsGoRadiusAwayFromTheSensor) {
  ObjectCentreOptions options;
  options.radius = 0.3;
  const Eigen::Vector2d sensor(0, 0);
  const Result<ObjectCentreEstimate> one =
      EstimateObjectCentre({Eigen::Vector2d(2, 0)}, {sensor}, options);
  ASSERT_TRUE(one.ok()) << one.message();
  EXPECT_EQ(one->model, ObjectCentreModel::kFewPoints);
  EXPECT_TRUE(one->degenerate);
  EXPECT_LT((one->centre - Eigen::Vector2d(2.3, 0)).norm(), 1e-12);
  const Result<ObjectCentreEstimate> two = EstimateObjectCentre(
      {Eigen::Vector2d(0, 2.1), Eigen::Vector2d(0, 1.9)}, {sensor}, options);
  ASSERT_TRUE(two.ok()) << two.message();
  EXPECT_EQ(two->model, ObjectCentreModel::kFewPoints);
  EXPECT_LT((two->centre - Eigen::Vector2d(0, 2.3)).norm(), 1e-9);
  // Coincident points carry no shape either.
  const Result<ObjectCentreEstimate> same = EstimateObjectCentre(
      std::vector<Eigen::Vector2d>(5, Eigen::Vector2d(0, -1)),
      {sensor},
      options);
  ASSERT_TRUE(same.ok()) << same.message();
  EXPECT_EQ(same->model, ObjectCentreModel::kFewPoints);
  EXPECT_LT((same->centre - Eigen::Vector2d(0, -1.3)).norm(), 1e-12);
}

// The sanity bound: a fitted centre farther than max_offset_factor * r from
// the centroid is rejected. On a noiseless half circle the centroid is
// 2r/pi = 0.64 r from the centre: accepted under the default 1.5 r, rejected
// (flat-face fallback, r from the centroid) under 0.5 r.
TEST(ObjectCentre, FitsFartherThanTheBoundAreRejected) {
  std::mt19937 rng(11);
  const double r = 0.3;
  const Eigen::Vector2d c(2.0, 1.0);
  const Arc arc = MakeArc(c, r, M_PI, 0.7, 100, 0.0, &rng);
  const Eigen::Vector2d m = Centroid(arc.points);
  ASSERT_NEAR((m - c).norm(), 2 * r / M_PI, 0.01 * r);
  ObjectCentreOptions options;
  options.radius = r;
  const Result<ObjectCentreEstimate> e =
      EstimateObjectCentre(arc.points, arc.views, options);
  ASSERT_TRUE(e.ok()) << e.message();
  EXPECT_EQ(e->model, ObjectCentreModel::kCircle);
  EXPECT_LT((e->centre - c).norm(), 1e-6);
  options.max_offset_factor = 0.5;
  const Result<ObjectCentreEstimate> tight =
      EstimateObjectCentre(arc.points, arc.views, options);
  ASSERT_TRUE(tight.ok()) << tight.message();
  EXPECT_NE(tight->model, ObjectCentreModel::kCircle);
  EXPECT_TRUE(tight->degenerate);
  EXPECT_NEAR((tight->centre - m).norm(), r, 1e-12);
}

// Whatever the input (noise blobs, long walls, outliers behind the object,
// concave surfaces seen from inside, an arc of a much larger circle), the
// answer stays within the bound of the centroid.
TEST(ObjectCentre, AnswerNeverLeavesTheBound) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double r = 0.3;
  std::vector<std::pair<std::vector<Eigen::Vector2d>, Eigen::Vector2d>> cases;
  std::vector<Eigen::Vector2d> p;
  for (int i = 0; i < 100; ++i) p.emplace_back(u(rng), u(rng));
  cases.push_back({p, Eigen::Vector2d(0, -5)});  // blob
  p.clear();
  for (int i = 0; i < 100; ++i) p.emplace_back(-1.5 + 3.0 * i / 99, 0.0);
  cases.push_back({p, Eigen::Vector2d(0, -3)});  // a wall 10 r long
  p.clear();
  for (int i = 0; i < 50; ++i) {
    const double a = M_PI * i / 49;
    p.push_back(r * Eigen::Vector2d(std::cos(a), std::sin(a)));
  }
  for (int i = 0; i < 20; ++i) p.emplace_back(-0.2 + 0.02 * i, -1.5);
  cases.push_back({p, Eigen::Vector2d(0, 4)});  // outliers behind
  p.clear();
  for (int i = 0; i < 100; ++i) {
    const double a = -0.75 * M_PI + 0.5 * M_PI * i / 99;
    p.push_back(Eigen::Vector2d(std::cos(a), std::sin(a)));
  }
  cases.push_back({p, Eigen::Vector2d(0, 0)});  // concave, from inside
  p.clear();
  for (int i = 0; i < 100; ++i) {
    const double a = 0.25 * M_PI + 0.5 * M_PI * i / 99;
    p.push_back(1.5 * Eigen::Vector2d(std::cos(a), std::sin(a)));
  }
  cases.push_back({p, Eigen::Vector2d(0, 5)});  // arc of a 5 r circle
  ObjectCentreOptions options;
  options.radius = r;
  for (size_t i = 0; i < cases.size(); ++i) {
    const Result<ObjectCentreEstimate> e =
        EstimateObjectCentre(cases[i].first, {cases[i].second}, options);
    ASSERT_TRUE(e.ok()) << e.message();
    EXPECT_LE((e->centre - Centroid(cases[i].first)).norm(),
              options.max_offset_factor * r + 1e-12)
        << "case " << i;
  }
}

TEST(ObjectCentre, BadInputIsAClearError) {
  const double nan = std::nan("");
  const std::vector<Eigen::Vector2d> pts = {
      Eigen::Vector2d(0, 1), Eigen::Vector2d(1, 1), Eigen::Vector2d(2, 1.2)};
  const std::vector<Eigen::Vector2d> view = {Eigen::Vector2d(0, 0)};
  EXPECT_THAT(EstimateObjectCentre({}, view).message(), HasSubstr("points"));
  std::vector<Eigen::Vector2d> bad = pts;
  bad[1].y() = nan;
  EXPECT_THAT(EstimateObjectCentre(bad, view).message(),
              HasSubstr("points[1]: not finite"));
  EXPECT_THAT(EstimateObjectCentre(pts, {Eigen::Vector2d(nan, 0)}).message(),
              HasSubstr("viewpoints[0]: not finite"));
  EXPECT_THAT(EstimateObjectCentre(pts, {view[0], view[0]}).message(),
              HasSubstr("viewpoints: 2 given"));
  ObjectCentreOptions options;
  options.radius = nan;
  EXPECT_THAT(EstimateObjectCentre(pts, view, options).message(),
              HasSubstr("options.radius"));
  options.radius = -1.0;
  EXPECT_FALSE(EstimateObjectCentre(pts, view, options).ok());
  options = ObjectCentreOptions();
  options.max_radius = 0.01;
  EXPECT_THAT(EstimateObjectCentre(pts, view, options).message(),
              HasSubstr("max_radius"));
  options = ObjectCentreOptions();
  options.circle_evidence = nan;
  EXPECT_THAT(EstimateObjectCentre(pts, view, options).message(),
              HasSubstr("circle_evidence"));
}

}  // namespace
}  // namespace dynojepp

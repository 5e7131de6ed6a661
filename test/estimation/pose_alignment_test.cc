#include "dynojepp/estimation/pose_alignment.h"

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "ceres/ceres.h"
#include "dynojepp/factors/pose_prior_factor.h"
#include "dynojepp/factors/static_point_factor.h"
#include "dynojepp/geometry/se3_manifold.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

double TranslationError(const SE3d& a, const SE3d& b) {
  return (a.inverse() * b).Log().head<3>().norm();
}
double RotationError(const SE3d& a, const SE3d& b) {
  return (a.inverse() * b).Log().tail<3>().norm();
}

SE3d RandomPose(std::mt19937* rng, double t_sigma, double r_sigma) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vector6d xi;
  for (int i = 0; i < 3; ++i) xi[i] = t_sigma * n(*rng);
  for (int i = 3; i < 6; ++i) xi[i] = r_sigma * n(*rng);
  return SE3d::Exp(xi);
}

// Points 1..8 m ahead of a robot at X_true, measured in its body frame with
// depth-dominated noise (sigma 1 cm across the ray, 3 % of the range along
// it); `outliers` of them replaced by a measurement 0.5..2 m off.
struct Scene {
  SE3d X_true;
  std::vector<AlignmentPoint> points;
};

Scene MakeScene(uint32_t seed, int n, double outlier_fraction) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  Scene s;
  s.X_true = RandomPose(&rng, 2.0, 1.0);
  const int outliers = static_cast<int>(outlier_fraction * n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d z_true(4.5 + 3.5 * u(rng), 3.0 * u(rng), u(rng));
    const Eigen::Vector3d ray = z_true.normalized();
    const double along = 0.03 * z_true.norm(), across = 0.01;
    const Eigen::Matrix3d cov =
        across * across * Eigen::Matrix3d::Identity() +
        (along * along - across * across) * ray * ray.transpose();
    const Eigen::Matrix3d L = cov.llt().matrixL();
    AlignmentPoint p;
    p.m_world = s.X_true * z_true;
    p.z_body = z_true + L * Eigen::Vector3d(g(rng), g(rng), g(rng));
    if (i < outliers) {
      const Eigen::Vector3d dir =
          Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
      p.z_body += (1.25 + 0.75 * u(rng)) * dir;
    }
    // Upper-triangular square root of the information (factors' convention).
    const Eigen::Matrix3d info = cov.inverse();
    p.sqrt_info = info.llt().matrixU();
    s.points.push_back(p);
  }
  return s;
}

// Ground truth: a prior 0.3 m / 5 deg off, no prior term: the alignment
// lands within the noise of the truth.
TEST(AlignPose, RecoversTheTruePoseFromAPerturbedStart) {
  for (uint32_t seed = 1; seed <= 5; ++seed) {
    const Scene s = MakeScene(seed, 200, 0.0);
    std::mt19937 rng(100 + seed);
    const SE3d start =
        s.X_true *
        SE3d::Exp((Vector6d() << 0.2, -0.2, 0.1, 0.05, -0.04, 0.06).finished());
    const PoseAlignment a =
        AlignPose(s.points, start, Matrix6d::Zero(), PoseAlignmentOptions());
    ASSERT_TRUE(a.aligned) << a.reason;
    EXPECT_LT(TranslationError(a.T_world_body, s.X_true), 0.01) << seed;
    EXPECT_LT(RotationError(a.T_world_body, s.X_true), 0.002) << seed;
    EXPECT_LT(a.final_cost, a.initial_cost);
    EXPECT_GT(a.num_inliers, 130);  // chi2(3) <= 4: 74 %
  }
}

// 25 % gross outliers: the Huber reweighting keeps the pose within a few
// noise levels, while the same alignment with the loss switched off
// (threshold 1e6: plain weighted least squares) is pulled far off.
TEST(AlignPose, IsRobustToOutliers) {
  for (uint32_t seed = 1; seed <= 5; ++seed) {
    const Scene s = MakeScene(seed, 200, 0.25);
    const SE3d start =
        s.X_true *
        SE3d::Exp((Vector6d() << 0.05, 0.05, 0.0, 0.0, 0.0, 0.03).finished());
    PoseAlignmentOptions robust;
    const PoseAlignment a =
        AlignPose(s.points, start, Matrix6d::Zero(), robust);
    ASSERT_TRUE(a.aligned) << a.reason;
    EXPECT_LT(TranslationError(a.T_world_body, s.X_true), 0.03) << seed;
    EXPECT_LT(RotationError(a.T_world_body, s.X_true), 0.005) << seed;
    EXPECT_LT(a.num_inliers, 170);  // the outliers are outside the threshold

    PoseAlignmentOptions plain;
    plain.huber_threshold = 1e6;
    const PoseAlignment b = AlignPose(s.points, start, Matrix6d::Zero(), plain);
    ASSERT_TRUE(b.aligned) << b.reason;
    EXPECT_GT(TranslationError(b.T_world_body, s.X_true),
              2.0 * TranslationError(a.T_world_body, s.X_true))
        << seed;
  }
}

// Independent reference: the same cost as a Ceres problem (the library's
// static point factors with the points constant, HuberLoss, the pose prior
// factor) solved with tight tolerances; AlignPose reaches the same minimum.
TEST(AlignPose, MatchesACeresSolveOfTheSameCost) {
  for (uint32_t seed = 1; seed <= 4; ++seed) {
    const Scene s = MakeScene(seed, 120, 0.1);
    std::mt19937 rng(200 + seed);
    const SE3d prior = s.X_true * RandomPose(&rng, 0.05, 0.02);
    // Odometry-like prior: 2 cm, 0.01 rad.
    const Matrix6d S_p =
        (Vector6d() << 50, 50, 50, 100, 100, 100).finished().asDiagonal();
    PoseAlignmentOptions options;
    options.max_iterations = 50;
    const PoseAlignment a = AlignPose(s.points, prior, S_p, options);
    ASSERT_TRUE(a.aligned) << a.reason;

    double x[7];
    prior.ToArray(x);
    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    std::vector<std::vector<double>> points;
    points.reserve(s.points.size());
    for (const AlignmentPoint& p : s.points) {
      points.emplace_back(p.m_world.data(), p.m_world.data() + 3);
      problem.AddResidualBlock(StaticPointFactor::Create(p.z_body, p.sqrt_info),
                               new ceres::HuberLoss(options.huber_threshold),
                               x,
                               points.back().data());
      problem.SetParameterBlockConstant(points.back().data());
    }
    problem.AddResidualBlock(PosePriorFactor::Create(prior, S_p), nullptr, x);
    problem.SetManifold(x, SharedSE3Manifold());
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.function_tolerance = 1e-16;
    so.gradient_tolerance = 1e-16;
    so.parameter_tolerance = 1e-16;
    so.max_num_iterations = 200;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    const SE3d reference = SE3d::FromArray(x);
    EXPECT_LT(TranslationError(a.T_world_body, reference), 1e-7) << seed;
    EXPECT_LT(RotationError(a.T_world_body, reference), 1e-8) << seed;
    EXPECT_NEAR(a.final_cost, summary.final_cost, 1e-8 * summary.final_cost);
    EXPECT_NEAR(AlignmentCost(s.points, reference, prior, S_p, 2.0),
                summary.final_cost,
                1e-9 * summary.final_cost);
    // The prior matters here: the minimum is not the prior-free one.
    const PoseAlignment free =
        AlignPose(s.points, prior, Matrix6d::Zero(), options);
    EXPECT_GT(TranslationError(free.T_world_body, reference), 1e-4);
  }
}

TEST(AlignPose, FallsBackToThePriorWhenItDoesNotApply) {
  const Scene s = MakeScene(7, 200, 0.0);
  const SE3d start = s.X_true * SE3d::Exp(Vector6d::Constant(0.01));
  PoseAlignmentOptions options;

  // Too few points.
  std::vector<AlignmentPoint> few(s.points.begin(), s.points.begin() + 5);
  PoseAlignment a = AlignPose(few, start, Matrix6d::Zero(), options);
  EXPECT_FALSE(a.aligned);
  EXPECT_EQ(a.reason, "too few points");
  EXPECT_LT(TranslationError(a.T_world_body, start), 1e-15);

  // Points on a line: the rotation about it is free.
  std::vector<AlignmentPoint> line = s.points;
  for (size_t i = 0; i < line.size(); ++i) {
    const Eigen::Vector3d z(1.0 + 0.03 * i, 0.0, 0.0);
    line[i].m_world = s.X_true * z;
    line[i].z_body = z;
  }
  a = AlignPose(line, start, Matrix6d::Zero(), options);
  EXPECT_FALSE(a.aligned);
  EXPECT_EQ(a.reason, "degenerate point spread");
  EXPECT_LT(TranslationError(a.T_world_body, start), 1e-15);

  // A non-finite measurement.
  std::vector<AlignmentPoint> bad = s.points;
  bad[3].z_body.x() = std::numeric_limits<double>::quiet_NaN();
  a = AlignPose(bad, start, Matrix6d::Zero(), options);
  EXPECT_FALSE(a.aligned);
  EXPECT_EQ(a.reason, "non-finite input");

  // Already at the minimum: no decrease, the start is kept.
  const PoseAlignment exact =
      AlignPose(s.points, start, Matrix6d::Zero(), options);
  ASSERT_TRUE(exact.aligned);
  a = AlignPose(s.points, exact.T_world_body, Matrix6d::Zero(), options);
  EXPECT_LT(TranslationError(a.T_world_body, exact.T_world_body), 1e-9);
}

}  // namespace
}  // namespace dynojepp

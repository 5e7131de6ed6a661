// EstimatorOptions::stagger_static_tracks (issue #8): the static tracks'
// restarts spread over the frames, so that the marginalisation no longer
// eliminates a whole generation of tracks every window_size + 1 frames,
// without losing accuracy.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <numeric>
#include <random>
#include <vector>

#include "dynojepp/estimation/estimator.h"
#include "dynojepp/eval/metrics.h"
#include "dynojepp/eval/synthetic_scene.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

struct Trace {
  std::vector<int> eliminated;  // static points, per marginalisation
  std::vector<int> early;
  double ate = 0.0;
};

template <typename Scene>
Trace RunScene(const Scene& scene, const EstimatorOptions& options) {
  Estimator est(options);
  Trace run;
  for (const FrameInput& in : scene.frames) {
    FrameSummary sum;
    const Status s = est.AddFrame(in, &sum);
    EXPECT_TRUE(s.ok()) << s.message();
    if (!sum.marginalized) continue;
    EXPECT_LE(sum.early_static_points, sum.marginalized_static_points);
    run.eliminated.push_back(sum.marginalized_static_points);
    run.early.push_back(sum.early_static_points);
  }
  run.ate = AbsoluteTrajectoryError(est.Trajectory(), scene.gt_poses);
  return run;
}

// A scene in which every static track lives on (the reference bench's
// case): the robot drives slowly down a corridor of landmarks that all stay
// measured (no field of view), with noisy odometry and noisy points.
struct PersistentScene {
  std::vector<FrameInput> frames;
  std::map<int64_t, SE3d> gt_poses;
};

PersistentScene MakePersistentScene(int frames, int points, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::vector<Eigen::Vector3d> landmarks;
  for (int i = 0; i < points; ++i) {
    landmarks.emplace_back(3.0 + 12.0 * uniform(rng),
                           -3.0 + 6.0 * uniform(rng),
                           -0.5 + 2.5 * uniform(rng));
  }
  const SE3d T_body_camera = DefaultTBodyCamera();
  const double sigma_point = 0.03;
  const Vector6d sigma_odo =
      (Vector6d() << 0.01, 0.01, 0.01, 0.002, 0.002, 0.002).finished();
  PersistentScene scene;
  SE3d X_prev;
  for (int k = 0; k < frames; ++k) {
    const double yaw = 0.05 * std::sin(0.1 * k);
    const SE3d X(
        Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())),
        Eigen::Vector3d(0.03 * k, 0.2 * std::sin(0.05 * k), 0.0));
    scene.gt_poses[k] = X;
    FrameInput in;
    in.frame = k;
    if (k > 0) {
      Vector6d n;
      for (int i = 0; i < 6; ++i) n[i] = sigma_odo[i] * normal(rng);
      OdometryMeasurement odo;
      odo.T_prev_curr = X_prev.inverse() * X * SE3d::Exp(n);
      odo.covariance = sigma_odo.cwiseAbs2().asDiagonal();
      in.odometry = odo;
    }
    const SE3d T_camera_world = (X * T_body_camera).inverse();
    for (int i = 0; i < points; ++i) {
      PointObservation p;
      p.track_id = i;
      p.p_camera =
          T_camera_world * landmarks[i] +
          sigma_point * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
      p.covariance = sigma_point * sigma_point * Eigen::Matrix3d::Identity();
      in.points.push_back(p);
    }
    scene.frames.push_back(in);
    X_prev = X;
  }
  return scene;
}

int Max(const std::vector<int>& v, size_t from) {
  int m = 0;
  for (size_t i = from; i < v.size(); ++i) m = std::max(m, v[i]);
  return m;
}

int Sum(const std::vector<int>& v) {
  return std::accumulate(v.begin(), v.end(), 0);
}

// Every track that the first frame starts leaves with it, restarts in the
// next frame and leaves again window_size + 1 frames later, so without
// staggering nearly all the eliminations fall on every (window_size + 1)-th
// marginalisation. With it, after the first window length of
// marginalisations, no marginalisation eliminates more than a small
// multiple of the mean, and the trajectory is at least as accurate (the
// restarts no longer coincide, so the window always holds tracks that link
// the old poses to the new).
TEST(StaggerStaticTracks, SpreadsTheRestartsAndKeepsTheAccuracy) {
  const PersistentScene scene = MakePersistentScene(90, 120, 5);
  EstimatorOptions options;
  options.window_size = 10;
  options.stagger_static_tracks = false;
  const Trace plain = RunScene(scene, options);
  options.stagger_static_tracks = true;
  const Trace staggered = RunScene(scene, options);
  options.window_size = static_cast<int>(scene.frames.size()) + 1;
  const double batch = RunScene(scene, options).ate;
  options.window_size = 10;
  ASSERT_EQ(plain.eliminated.size(), staggered.eliminated.size());
  ASSERT_GT(plain.eliminated.size(), 70u);
  const size_t settled = options.window_size + 1;  // one window length
  const int plain_spike = Max(plain.eliminated, settled);
  const int staggered_max = Max(staggered.eliminated, settled);
  const double mean = static_cast<double>(Sum(plain.eliminated)) /
                      static_cast<double>(plain.eliminated.size());
  std::cout << "static points eliminated per marginalisation: mean " << mean
            << ", max after the first window " << plain_spike << " (plain), "
            << staggered_max << " (staggered, " << Sum(staggered.early)
            << " early); ATE " << plain.ate << " / " << staggered.ate
            << " m (batch " << batch << ")\n";
  // Without staggering the spike is a whole generation.
  EXPECT_EQ(plain_spike, 120);
  EXPECT_EQ(Sum(plain.early), 0);
  // With it the spike is gone; the tracks were moved early, not dropped.
  EXPECT_GT(Sum(staggered.early), 0);
  EXPECT_LE(staggered_max, 2.0 * mean + 1.0);
  // About as many static variables in all (a track moved early restarts;
  // its observations are eliminated once either way).
  EXPECT_GT(Sum(staggered.eliminated), 0.9 * Sum(plain.eliminated));
  EXPECT_LT(Sum(staggered.eliminated), 1.3 * Sum(plain.eliminated));
  EXPECT_LT(staggered.ate, plain.ate);
  EXPECT_LT(staggered.ate, 2.0 * batch);
}

// Staggering applies to kMarginalizeTracks only; the other policies keep
// their points as before.
TEST(StaggerStaticTracks, OnlyMarginalizeTracksStaggers) {
  SyntheticSceneOptions so;
  so.frames = 30;
  so.static_points = 150;
  so.objects.clear();
  so.seed = 2;
  const SyntheticScene scene = MakeSyntheticScene(so);
  EstimatorOptions options;
  options.window_size = 6;
  options.stagger_static_tracks = true;
  for (PointMarginalization policy :
       {PointMarginalization::kMarkovBlanket,
        PointMarginalization::kDropObservations}) {
    options.point_marginalization = policy;
    const Trace run = RunScene(scene, options);
    EXPECT_FALSE(run.early.empty());
    EXPECT_EQ(Sum(run.early), 0);
  }
}

}  // namespace
}  // namespace dynojepp

#include "dynojepp/estimation/estimator.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <map>
#include <set>

#include "Eigen/Eigenvalues"
#include "dynojepp/estimation/keys.h"
#include "dynojepp/eval/metrics.h"
#include "dynojepp/eval/synthetic_scene.h"
#include "dynojepp/graph/directed_solver.h"
#include "dynojepp/graph/flow_policy.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

using ::testing::HasSubstr;

struct RunResult {
  double ate = 0.0;
  MotionErrorSummary me;
  RelativePoseError rpe;
};

std::string PolicyName(
    const ::testing::TestParamInfo<PointMarginalization>& info) {
  switch (info.param) {
    case PointMarginalization::kMarkovBlanket:
      return "MarkovBlanket";
    case PointMarginalization::kMarginalizeTracks:
      return "MarginalizeTracks";
    case PointMarginalization::kDropObservations:
      return "DropObservations";
    case PointMarginalization::kMarginalizeAllTracks:
      return "MarginalizeAllTracks";
  }
  return "Unknown";
}

RunResult RunScene(const SyntheticScene& scene,
                   const EstimatorOptions& options,
                   Estimator* est) {
  for (const FrameInput& in : scene.frames) {
    const Status s = est->AddFrame(in);
    EXPECT_TRUE(s.ok()) << s.message();
  }
  RunResult r;
  r.ate = AbsoluteTrajectoryError(est->Trajectory(), scene.gt_poses);
  r.rpe = OneFrameRelativePoseError(est->Trajectory(), scene.gt_poses);
  std::map<int64_t, std::map<int64_t, SE3d>> motions;
  for (int64_t object : est->Objects())
    motions[object] = est->FrameToFrameMotions(object);
  r.me = MeanMotionError(motions, scene.gt_object_poses);
  return r;
}

TEST(Estimator, DefaultCameraIsTheOpticalFrameOnAnXForwardZUpBody) {
  const SE3d T = DefaultTBodyCamera();
  EXPECT_LT((T * Eigen::Vector3d(0, 0, 2) - Eigen::Vector3d(2, 0, 0)).norm(),
            1e-12);  // forward
  EXPECT_LT((T * Eigen::Vector3d(1, 0, 0) - Eigen::Vector3d(0, -1, 0)).norm(),
            1e-12);  // right
  EXPECT_LT((T * Eigen::Vector3d(0, 1, 0) - Eigen::Vector3d(0, 0, -1)).norm(),
            1e-12);  // down
}

// A robot facing +y (yaw 90 deg) at (1, 2, 0.5) sees a point 3 m straight
// ahead of its camera, 0.2 m to the right and 0.1 m below the optical axis:
// the point is at world (1 + 0.2, 2 + 3, 0.5 - 0.1).
TEST(Estimator, CameraMeasurementsLandWhereTheRobotLooks) {
  EstimatorOptions options;
  options.initial_pose = SE3d(
      Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ())),
      Eigen::Vector3d(1, 2, 0.5));
  Estimator est(options);
  FrameInput in;
  in.frame = 0;
  PointObservation p;
  p.track_id = 7;
  p.p_camera = Eigen::Vector3d(0.2, 0.1, 3.0);
  in.points.push_back(p);
  ASSERT_TRUE(est.AddFrame(in).ok());
  const Result<Eigen::Vector3d> m = est.StaticPoint(7);
  ASSERT_TRUE(m.ok()) << m.message();
  EXPECT_LT((*m - Eigen::Vector3d(1.2, 5.0, 0.4)).norm(), 1e-6)
      << m->transpose();

  // With a camera mounted 0.3 m ahead and 0.5 m above the body origin.
  EstimatorOptions mounted = options;
  mounted.T_body_camera.translation() = Eigen::Vector3d(0.3, 0.0, 0.5);
  Estimator est2(mounted);
  ASSERT_TRUE(est2.AddFrame(in).ok());
  EXPECT_LT((*est2.StaticPoint(7) - Eigen::Vector3d(1.2, 5.3, 0.9)).norm(),
            1e-6);
}

// Noise-free measurements: the estimate is the truth (poses, frame-to-frame
// motions, including the keyframes started when object 1 re-enters the view).
TEST(Estimator, RecoversTheTruthWithoutNoise) {
  SyntheticSceneOptions so;
  so.frames = 60;
  so.add_noise = false;
  const SyntheticScene scene = MakeSyntheticScene(so);
  EstimatorOptions options;
  options.window_size = 10;
  Estimator est(options);
  const RunResult r = RunScene(scene, options, &est);
  EXPECT_LT(r.ate, 1e-6);
  ASSERT_EQ(r.me.per_object.size(), 2u);
  EXPECT_GT(r.me.per_object.at(0).frames, 40);
  EXPECT_GT(r.me.per_object.at(1).frames, 10);
  EXPECT_LT(r.me.me_t, 1e-6);
  EXPECT_LT(r.me.me_r_deg, 1e-4);
  EXPECT_EQ(est.WindowFrames().size(), 10u);
}

// Each object's motions form one chain (Window::SetChain, the chain id the
// object id): SchurLmSolve's chain preconditioner takes them together. No
// other block is in a chain.
TEST(Estimator, MotionsOfAnObjectAreOneChain) {
  SyntheticSceneOptions so;
  so.frames = 12;
  const SyntheticScene scene = MakeSyntheticScene(so);
  EstimatorOptions options;
  options.window_size = 10;
  Estimator est(options);
  for (const FrameInput& in : scene.frames) ASSERT_TRUE(est.AddFrame(in).ok());
  int motions = 0;
  for (const BlockInfo* info : est.window().Blocks()) {
    if (info->key.symbol == 'h') {
      EXPECT_EQ(info->chain, info->key.i);
      ++motions;
    } else {
      EXPECT_EQ(info->chain, -1) << info->key.symbol;
    }
  }
  EXPECT_GT(motions, 10);
}

TEST(Estimator, ObjectReappearingAfterAGapStartsANewKeyframe) {
  SyntheticSceneOptions so;
  so.frames = 30;
  so.add_noise = false;
  SyntheticScene scene = MakeSyntheticScene(so);
  for (int k = 12; k < 15; ++k) {  // object 0 unseen at frames 12..14
    auto& pts = scene.frames[k].points;
    pts.erase(std::remove_if(
                  pts.begin(),
                  pts.end(),
                  [](const PointObservation& p) { return p.object_id == 0; }),
              pts.end());
  }
  Estimator est;
  RunScene(scene, EstimatorOptions(), &est);
  ASSERT_TRUE(est.Motion(0, 11).ok());
  EXPECT_FALSE(est.Motion(0, 13).ok());
  EXPECT_THAT(est.Motion(0, 13).message(),
              HasSubstr("object 0: no motion at frame 13"));
  // Frame 15 is a new keyframe: H = I there.
  const SE3d H15 = *est.Motion(0, 15);
  EXPECT_LT(H15.Log().norm(), 1e-6);
  // The motion continues correctly after the keyframe.
  const SE3d truth =
      scene.gt_object_poses[0][16] * scene.gt_object_poses[0][15].inverse();
  const SE3d E = truth.inverse() * *est.FrameToFrameMotion(0, 16);
  EXPECT_LT(E.Log().norm(), 1e-6);
  EXPECT_FALSE(est.FrameToFrameMotion(0, 15).ok());  // not seen at 14
}

// Bad input: a clear error naming the field, and the state unchanged.
TEST(Estimator, BadInputIsRejectedAndLeavesTheStateUnchanged) {
  Estimator est;
  FrameInput f0;
  f0.frame = 0;
  PointObservation p;
  p.track_id = 1;
  p.p_camera = Eigen::Vector3d(0, 0, 2);
  f0.points = {p};
  ASSERT_TRUE(est.AddFrame(f0).ok());
  const int blocks = est.window().NumBlocks();
  const int factors = est.window().NumFactors();

  FrameInput f1;
  f1.frame = 1;
  f1.odometry = OdometryMeasurement();
  f1.points = {p};
  auto expect_error = [&](const FrameInput& in, const std::string& what) {
    const Status s = est.AddFrame(in);
    EXPECT_FALSE(s.ok());
    EXPECT_THAT(s.message(), HasSubstr(what));
    EXPECT_EQ(est.Frames().size(), 1u);
    EXPECT_EQ(est.window().NumBlocks(), blocks);
    EXPECT_EQ(est.window().NumFactors(), factors);
  };
  FrameInput bad = f1;
  bad.points.push_back(p);
  bad.points[1].track_id = 2;
  bad.points[1].p_camera.y() = std::numeric_limits<double>::quiet_NaN();
  expect_error(bad, "points[1].p_camera: not finite");
  bad = f1;
  bad.points[0].covariance(0, 0) = -1.0;
  expect_error(bad, "points[0].covariance");
  bad = f1;
  bad.points[0].object_id = 3;
  expect_error(bad,
               "points[0].object_id: track 1 belonged to the static scene");
  bad = f1;
  bad.points[0].object_id = -4;
  bad.points[0].track_id = 99;
  expect_error(bad, "points[0].object_id: -4");
  bad = f1;
  bad.points.push_back(p);
  expect_error(bad, "points[1].track_id: 1 appears twice");
  bad = f1;
  bad.frame = 0;
  expect_error(bad, "frame: 0 is not after the last frame 0");
  bad = f1;
  bad.odometry.reset();
  expect_error(bad, "odometry: required");
  bad = f1;
  bad.odometry->T_prev_curr.translation().x() =
      std::numeric_limits<double>::infinity();
  expect_error(bad, "odometry.T_prev_curr");
  bad = f1;
  bad.global_pose = GlobalPoseMeasurement();
  bad.global_pose->p_world.z() = std::numeric_limits<double>::quiet_NaN();
  expect_error(bad, "global_pose.p_world");

  // The good frame still goes in afterwards.
  EXPECT_TRUE(est.AddFrame(f1).ok());

  // Queries on unknown ids.
  EXPECT_THAT(est.Pose(5).message(), HasSubstr("frame 5: unknown"));
  EXPECT_THAT(est.Motion(7, 0).message(), HasSubstr("object 7: unknown"));
  EXPECT_THAT(est.ObjectPose(7, 0).message(), HasSubstr("object 7: unknown"));
  EXPECT_THAT(est.PoseCovariance(9).message(),
              HasSubstr("frame 9: not in the window"));
  EXPECT_FALSE(est.StaticPoint(42).ok());

  EstimatorOptions bad_options;
  bad_options.window_size = 1;
  Estimator invalid(bad_options);
  EXPECT_THAT(invalid.AddFrame(f0).message(), HasSubstr("options.window_size"));
}

// Fixed-lag with marginalisation against the full batch on a noisy scene.
class FixedLagVsBatchTest
    : public ::testing::TestWithParam<PointMarginalization> {};

TEST_P(FixedLagVsBatchTest, AccuracyWithinAFactorOfBatch) {
  SyntheticSceneOptions so;
  so.frames = 60;
  so.static_points = 150;
  so.seed = 3;
  const SyntheticScene scene = MakeSyntheticScene(so);

  EstimatorOptions batch_options;
  batch_options.window_size = so.frames + 1;  // never marginalises
  Estimator batch(batch_options);
  const RunResult b = RunScene(scene, batch_options, &batch);

  EstimatorOptions lag_options;
  lag_options.window_size = 10;
  lag_options.point_marginalization = GetParam();
  Estimator lag(lag_options);
  const RunResult f = RunScene(scene, lag_options, &lag);

  std::cout << "batch ATE " << b.ate << " ME_t " << b.me.me_t << " ME_r "
            << b.me.me_r_deg << " | lag ATE " << f.ate << " ME_t " << f.me.me_t
            << " ME_r " << f.me.me_r_deg << "\n";
  EXPECT_LT(f.ate, 2.0 * b.ate + 0.01);
  EXPECT_LT(f.me.me_t, 1.5 * b.me.me_t);
  EXPECT_LT(f.me.me_r_deg, 1.5 * b.me.me_r_deg);
  // Both well below the noise-only dead-reckoning level.
  EXPECT_LT(b.ate, 0.2);

  // Marginal covariances are available and positive definite in the window.
  const Result<Matrix6d> c = lag.PoseCovariance(lag.WindowFrames().back());
  ASSERT_TRUE(c.ok()) << c.message();
  EXPECT_GT(
      Eigen::SelfAdjointEigenSolver<Matrix6d>(*c).eigenvalues().minCoeff(),
      0.0);
}

// kDropObservations is not held to this bound: it discards information by
// design (README, "Window and marginalisation", has its numbers).
INSTANTIATE_TEST_SUITE_P(
    Policies,
    FixedLagVsBatchTest,
    ::testing::Values(PointMarginalization::kMarkovBlanket,
                      PointMarginalization::kMarginalizeTracks),
    PolicyName);

}  // namespace
}  // namespace dynojepp

namespace dynojepp {
namespace {

// After sliding, every variable left in the window is still observed or
// constrained by a frame in the window: no point or motion is stranded, and
// nothing outside the window frames remains.
class WindowConsistencyTest
    : public ::testing::TestWithParam<PointMarginalization> {};

TEST_P(WindowConsistencyTest, NothingIsStranded) {
  SyntheticSceneOptions so;
  so.frames = 40;
  so.static_points = 100;
  const SyntheticScene scene = MakeSyntheticScene(so);
  EstimatorOptions options;
  options.window_size = 6;
  options.point_marginalization = GetParam();
  Estimator est(options);
  for (const FrameInput& in : scene.frames) {
    ASSERT_TRUE(est.AddFrame(in).ok());
    const std::vector<int64_t> frames = est.WindowFrames();
    ASSERT_LE(frames.size(), 6u);
    const std::set<int64_t> in_window(frames.begin(), frames.end());
    for (const Key& key : est.window().Keys()) {
      if (key.symbol == 'x') {
        EXPECT_TRUE(in_window.count(key.i)) << KeyToString(key);
      } else if (key.symbol == 'h') {
        EXPECT_TRUE(in_window.count(key.j)) << KeyToString(key);
        // The stored motion is the window's (UpdateFromWindow).
        const Result<SE3d> H = est.Motion(key.i, key.j);
        ASSERT_TRUE(H.ok()) << KeyToString(key);
        const double* d = est.window().Data(key);
        double stored[7];
        H->ToArray(stored);
        for (int c = 0; c < 7; ++c)
          EXPECT_EQ(stored[c], d[c]) << KeyToString(key) << " " << c;
      } else {
        // A point: at least one observation from a frame in the window.
        bool observed = false;
        for (ceres::ResidualBlockId id : est.window().FactorsOf(key)) {
          const FactorInfo* f = est.window().Factor(id);
          observed = observed || (f->keys.front().symbol == 'x' &&
                                  in_window.count(f->keys.front().i));
        }
        EXPECT_TRUE(observed) << KeyToString(key) << " at frame " << in.frame;
      }
    }
    // ObjectFrames: every frame with a stored motion of the object, in order
    // (against a search over every frame fed).
    for (int64_t object : est.Objects()) {
      std::vector<int64_t> with_motion;
      for (int64_t f : est.Frames())
        if (est.Motion(object, f).ok()) with_motion.push_back(f);
      EXPECT_EQ(est.ObjectFrames(object), with_motion) << object;
    }
    EXPECT_TRUE(est.ObjectFrames(-12345).empty());  // no such object
  }
  EXPECT_GE(est.Objects().size(), 2u);
}

INSTANTIATE_TEST_SUITE_P(
    Policies,
    WindowConsistencyTest,
    ::testing::Values(PointMarginalization::kMarkovBlanket,
                      PointMarginalization::kMarginalizeTracks,
                      PointMarginalization::kDropObservations,
                      PointMarginalization::kMarginalizeAllTracks),
    PolicyName);

}  // namespace
}  // namespace dynojepp

#include "ceres/autodiff_cost_function.h"
#include "dynojepp/geometry/se3_manifold.h"

namespace dynojepp {
namespace {

// A prediction-like factor that cannot be satisfied by p alone: a predicted
// position p pulled towards the translation of an estimated motion block plus
// an offset and towards the origin, r = [p - t(H) - 1; p]. Undirected, it
// would drag H (and through it the poses) towards the origin.
struct PullToMotion {
  template <typename T>
  bool operator()(const T* motion, const T* p, T* r) const {
    for (int i = 0; i < 3; ++i) {
      r[i] = T(10.0) * (p[i] - motion[i] - T(1.0));
      r[3 + i] = T(10.0) * p[i];
    }
    return true;
  }
};

// Issue 5's use of the window: prediction blocks and directed factors added
// through the flow policy are tagged, go away with their source when it is
// marginalised, never enter the prior, and leave the estimate untouched when
// solved with the library's DirectedSolver. (With plain Levenberg-Marquardt
// the estimate stopped up to ~4e-2 m short on motions - DESIGN.md Sec. 2,
// the merit-function pitfall; undirected, the same factor moves the motions
// by 0.4-0.7 m.)
TEST(Estimator, DirectedPredictionFactorsInTheWindowDoNotChangeTheEstimate) {
  SyntheticSceneOptions so;
  so.frames = 25;
  so.static_points = 100;
  const SyntheticScene scene = MakeSyntheticScene(so);
  EstimatorOptions options;
  options.window_size = 5;
  options.solver.function_tolerance = 1e-12;
  options.solver.gradient_tolerance = 1e-12;
  options.solver.parameter_tolerance = 1e-12;
  options.solver.max_num_iterations = 50;
  options.solver.use_nonmonotonic_steps = true;
  Estimator plain(options), shared(options);
  // Directed factors bound to the library's directed solver (default policy,
  // graph/directed_solver.h), added by the flow policy.
  DirectedSolver solver;
  AddFactorFn add =
      MakeFlowAddFactorFn(FlowConfig::kDirected, &solver, &shared.window());
  int added = 0;
  for (const FrameInput& in : scene.frames) {
    ASSERT_TRUE(plain.AddFrame(in).ok());
    ASSERT_TRUE(shared.AddMeasurements(in).ok());
    const Key motion = MotionKey(0, in.frame);
    if (shared.window().Has(motion)) {
      const double zero[3] = {0, 0, 0};
      double* p = shared.window().AddBlock(
          Key{'p', 0, in.frame}, Module::kPrediction, in.frame, 3, zero);
      ASSERT_NE(p, nullptr);
      const auto id =
          add(Module::kPrediction,
              new ceres::AutoDiffCostFunction<PullToMotion, 6, 7, 3>(
                  new PullToMotion),
              nullptr,
              {shared.window().Data(motion), p});
      ASSERT_NE(id, nullptr);
      EXPECT_TRUE(shared.window().Factor(id)->directed);
      ++added;
    }
    const SolveReport report =
        solver.Solve(options.solver, &shared.window().problem());
    ASSERT_TRUE(report.usable()) << report.message;
    ASSERT_TRUE(shared.FinishFrame().ok());
    EXPECT_LT((plain.Pose(in.frame)->translation() -
               shared.Pose(in.frame)->translation())
                  .norm(),
              1e-6)
        << "frame " << in.frame;
    // The prediction block is (near) optimal given its source:
    // p = (t(H) + 1) / 2, and the source stays near the estimation-only one.
    const double* p = shared.window().Data(Key{'p', 0, in.frame});
    if (p != nullptr) {
      const Eigen::Vector3d t = shared.Motion(0, in.frame)->translation();
      EXPECT_LT((Eigen::Vector3d(p[0], p[1], p[2]) -
                 0.5 * (t + Eigen::Vector3d::Ones()))
                    .norm(),
                1e-5);  // measured <= 1.2e-6 with these tolerances
      EXPECT_LT((plain.Motion(0, in.frame)->translation() - t).norm(), 1e-6);
    }
    // Every prediction factor left touches a motion still in the window.
    for (ceres::ResidualBlockId id :
         shared.window().FactorsOfModule(Module::kPrediction)) {
      EXPECT_TRUE(shared.window().Has(shared.window().Factor(id)->keys[0]));
    }
  }
  EXPECT_GT(added, 10);
  EXPECT_LE(shared.window().FactorsOfModule(Module::kPrediction).size(), 6u);
}

}  // namespace
}  // namespace dynojepp

namespace dynojepp {
namespace {

struct StartErrors {
  double pose_t = 0.0, pose_r = 0.0;      // mean |X_init vs X_solved|
  double motion_t = 0.0, motion_r = 0.0;  // mean |H_init vs H_solved|
  int iterations = 0;
};

// The new frame's initial values (read back after AddMeasurements) against
// the values the window solve gives them.
StartErrors StartErrorsOf(const SyntheticScene& scene, bool align) {
  EstimatorOptions options;
  options.window_size = 10;
  options.align_new_pose = align;
  options.align_new_motions = align;
  Estimator est(options);
  StartErrors e;
  int poses = 0, motions = 0;
  for (const FrameInput& in : scene.frames) {
    EXPECT_TRUE(est.AddMeasurements(in).ok());
    const SE3d X0 = *est.Pose(in.frame);
    std::map<int64_t, SE3d> H0;
    for (int64_t object : est.Objects()) {
      const Result<SE3d> H = est.Motion(object, in.frame);
      if (H.ok()) H0[object] = *H;
    }
    ceres::Solver::Summary summary;
    ceres::Solve(options.solver, &est.window().problem(), &summary);
    e.iterations += static_cast<int>(summary.iterations.size()) - 1;
    EXPECT_TRUE(est.FinishFrame().ok());
    if (in.frame < 3) continue;
    const Vector6d dx = (X0.inverse() * *est.Pose(in.frame)).Log();
    e.pose_t += dx.head<3>().norm();
    e.pose_r += dx.tail<3>().norm();
    ++poses;
    for (const auto& [object, H] : H0) {
      const Vector6d dh = (H.inverse() * *est.Motion(object, in.frame)).Log();
      if (dh.norm() == 0.0) continue;  // a keyframe (H = I, held by a prior)
      e.motion_t += dh.head<3>().norm();
      e.motion_r += dh.tail<3>().norm();
      ++motions;
    }
  }
  e.pose_t /= poses;
  e.pose_r /= poses;
  e.motion_t /= std::max(1, motions);
  e.motion_r /= std::max(1, motions);
  return e;
}

// Issue 8: aligning the new frame to the points already in the window
// starts it much nearer the solved estimate than the odometry prediction
// (and the Umeyama fit from it) does, so the window solve has less to do.
TEST(Estimator, NewFrameAlignmentStartsNearerTheSolvedEstimate) {
  SyntheticSceneOptions so;
  so.frames = 40;
  so.odometry_sigma_t = 0.03;
  so.odometry_sigma_r = 0.01;
  const SyntheticScene scene = MakeSyntheticScene(so);
  const StartErrors aligned = StartErrorsOf(scene, true);
  const StartErrors odometry = StartErrorsOf(scene, false);
  std::cout << "start error vs solved: pose " << aligned.pose_t << " m "
            << aligned.pose_r << " rad (odometry " << odometry.pose_t << " m "
            << odometry.pose_r << " rad); motion " << aligned.motion_t << " m "
            << aligned.motion_r << " rad (" << odometry.motion_t << " m "
            << odometry.motion_r << " rad); LM iterations "
            << aligned.iterations << " (" << odometry.iterations << ")\n";
  EXPECT_LT(aligned.pose_t, 0.3 * odometry.pose_t);
  EXPECT_LT(aligned.pose_r, 0.3 * odometry.pose_r);
  EXPECT_LT(aligned.motion_t, 0.7 * odometry.motion_t);
  EXPECT_LT(aligned.motion_r, 0.7 * odometry.motion_r);
  EXPECT_LE(aligned.iterations, odometry.iterations);
}

}  // namespace
}  // namespace dynojepp

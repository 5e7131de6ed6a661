#include "dynojepp/prediction/track_gate.h"

#include <cmath>
#include <random>

#include "ceres/ceres.h"
#include "dynojepp/geometry/se2.h"
#include "dynojepp/geometry/se3_manifold.h"
#include "dynojepp/graph/directed_solver.h"
#include "dynojepp/graph/flow_policy.h"
#include "dynojepp/prediction/object_predictor.h"
#include "dynojepp/sim/dynamic_object.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

// The simulator's object body points (3 rings x 12 on a 0.3 m x 0.6 m
// cylinder), in the object frame.
std::vector<Eigen::Vector3d> BodyPoints() {
  return sim::ObjectBodyPoints(sim::ObjectSpec());
}

// The body points facing a camera on the -x side whose azimuth (in the
// object frame, 0 = facing the camera) lies within +-half_width.
std::vector<Eigen::Vector3d> VisibleArc(double half_width) {
  std::vector<Eigen::Vector3d> out;
  for (const Eigen::Vector3d& p : BodyPoints()) {
    const double azimuth = std::atan2(p.y(), -p.x());
    if (std::abs(azimuth) <= half_width + 1e-9) out.push_back(p);
  }
  return out;
}

FrameInput Frame(int64_t k,
                 int64_t object,
                 const std::vector<Eigen::Vector3d>& points) {
  FrameInput f;
  f.frame = k;
  int64_t track = 100;
  for (const Eigen::Vector3d& p : points) {
    PointObservation o;
    o.track_id = track++;
    o.object_id = object;
    o.p_camera = p + Eigen::Vector3d(0.0, 0.0, 3.0);
    f.points.push_back(o);
  }
  PointObservation s;  // a static point, ignored by the gate
  s.track_id = 1;
  s.p_camera = Eigen::Vector3d(1, 2, 5);
  f.points.push_back(s);
  return f;
}

TEST(TrackGateTest, SpreadOfTheSimulatorsObjectViews) {
  // The numbers quoted in TrackGateConfig::min_point_spread.
  const TrackGateConfig config;
  const ObjectObservationQuality side = AssessObservation(VisibleArc(M_PI / 2));
  EXPECT_EQ(side.num_points, 20);
  EXPECT_NEAR(side.spread[1], 0.134, 0.001);
  EXPECT_TRUE(WellObserved(config, side));
  // One column of points (a sliver behind a shelf edge): collinear.
  const ObjectObservationQuality column = AssessObservation(VisibleArc(1e-3));
  EXPECT_LT(column.spread[1], 1e-9);
  EXPECT_FALSE(WellObserved(config, column));
  // Two columns 15 degrees apart: 4 points, too few.
  const ObjectObservationQuality two = AssessObservation(VisibleArc(0.27));
  EXPECT_EQ(two.num_points, 4);
  EXPECT_NEAR(two.spread[1], 0.055, 0.001);
  EXPECT_FALSE(WellObserved(config, two));
  // Three columns (+-30 degrees), 8 points: the first well-observed view.
  const ObjectObservationQuality three = AssessObservation(VisibleArc(0.53));
  EXPECT_EQ(three.num_points, 8);
  EXPECT_NEAR(three.spread[1], 0.113, 0.001);
  EXPECT_TRUE(WellObserved(config, three));
}

TEST(TrackGateTest, NeedsThreeWellObservedFramesInTheTrack) {
  TrackGate gate;
  const auto good = VisibleArc(M_PI / 2);
  const auto sliver = VisibleArc(1e-3);
  gate.Observe(Frame(0, 7, sliver));
  gate.Observe(Frame(1, 7, sliver));
  // A two-frame collinear track: not trusted.
  EXPECT_FALSE(gate.Trusted(7, 1));
  EXPECT_EQ(gate.WellObservedFrames(7), 0);
  gate.Observe(Frame(2, 7, good));
  gate.Observe(Frame(3, 7, good));
  EXPECT_FALSE(gate.Trusted(7, 3)) << "two good frames only";
  gate.Observe(Frame(4, 7, good));
  EXPECT_TRUE(gate.Trusted(7, 4));
  EXPECT_TRUE(gate.LastFrameWellObserved(7));
  EXPECT_FALSE(gate.Trusted(7, 3)) << "not its last observed frame";
  EXPECT_FALSE(gate.Trusted(8, 4)) << "unknown object";
  // A trusted track stays trusted through a sliver of a view.
  gate.Observe(Frame(5, 7, sliver));
  EXPECT_TRUE(gate.Trusted(7, 5));
  EXPECT_FALSE(gate.LastFrameWellObserved(7));
  // Out of view: the status at its last frame is kept.
  gate.Observe(Frame(6, 9, good));
  EXPECT_TRUE(gate.Trusted(7, 5));
  EXPECT_EQ(gate.LastObservedFrame(7), 5);
  // Back in view after a gap: a new track.
  gate.Observe(Frame(7, 7, good));
  EXPECT_FALSE(gate.Trusted(7, 7));
  EXPECT_EQ(gate.WellObservedFrames(7), 1);
  // Poor frames do not count, but do not break the track either.
  gate.Observe(Frame(8, 7, sliver));
  gate.Observe(Frame(9, 7, good));
  EXPECT_FALSE(gate.Trusted(7, 9));
  gate.Observe(Frame(10, 7, good));
  EXPECT_TRUE(gate.Trusted(7, 10));
}

TEST(TrackGateTest, NonFinitePointsDoNotCount) {
  TrackGate gate;
  auto points = VisibleArc(M_PI / 2);
  for (auto& p : points) p.x() = std::nan("");
  for (int k = 0; k < 4; ++k) gate.Observe(Frame(k, 3, points));
  EXPECT_FALSE(gate.Trusted(3, 3));
}

// A two-frame estimate with a large rotation error (as exp04_crossing's
// first frames: 141 degrees): the conservative anchor rolls out the centroid
// translation only, and the solved prediction (the same smoothing factors)
// follows it, while the unguarded roll-out swings far away.
TEST(ConservativeAnchorTest, RollsOutTheCentroidTranslationWithoutRotation) {
  Window window;
  DirectedSolver solver;
  const SE3d L_e(Eigen::Quaterniond::Identity(), Eigen::Vector3d(5, 2, 0.3));
  // True motion: 0.07 m per frame along +y, no rotation. Estimated H_f
  // carries a spurious 2.46 rad (141 degree) yaw change about the CoM.
  const SE3d L_prev = L_e;
  const Eigen::Vector3d d_true(0.0, 0.07, 0.0);
  const SE3d L_last(
      Eigen::Quaterniond(Eigen::AngleAxisd(2.46, Eigen::Vector3d::UnitZ())),
      L_e.translation() + d_true);
  PredictionAnchor anchor;
  anchor.object = 2;
  anchor.L_e = L_e;
  anchor.last_frame = 6;
  anchor.radius = 0.3;
  double buffer[kPoseSize];
  (L_prev * L_e.inverse()).ToArray(buffer);
  anchor.H_prev = window.AddBlock(
      {'h', 2, 5}, Module::kEstimation, 5, 7, buffer, SharedSE3Manifold());
  (L_last * L_e.inverse()).ToArray(buffer);
  anchor.H_last = window.AddBlock(
      {'h', 2, 6}, Module::kEstimation, 6, 7, buffer, SharedSE3Manifold());
  const PredictionAnchor raw = anchor;

  // Unguarded: W turns 141 degrees a frame about a point near the CoM, so
  // the predicted CoM circles near where it is instead of moving on.
  const std::vector<SE3d> roll_raw = RollOutMotion(
      SE3d::FromArray(raw.H_prev), SE3d::FromArray(raw.H_last), 30);
  const Eigen::Vector3d raw_end = (roll_raw.back() * L_e).translation();
  const Eigen::Vector3d true_end = L_last.translation() + 30 * d_true;
  EXPECT_GT((raw_end - true_end).norm(), 1.5);

  const PredictionConfig config;
  ASSERT_TRUE(MakeConservativeAnchor(config, &window, &anchor));
  EXPECT_TRUE(anchor.conservative);
  EXPECT_EQ(anchor.H_prev_estimate, raw.H_prev);
  EXPECT_NE(anchor.H_prev, raw.H_prev);
  EXPECT_TRUE(window.IsConstant(ConservativeAnchorKey(2, 6)));
  EXPECT_DOUBLE_EQ(anchor.radius, 0.3 + config.untrusted_radius_inflation);
  EXPECT_FALSE(MakeConservativeAnchor(config, &window, &anchor));

  const ObjectPredictionBlocks p = AddObjectPrediction(
      config,
      anchor,
      36,
      nullptr,
      {},
      &window,
      MakeFlowAddFactorFn(FlowConfig::kDirected, &solver, &window));
  ASSERT_EQ(p.motions.size(), 30u);
  // Perturb the initial values: the solve must find the translation-only
  // constant velocity by itself.
  for (double* H : p.motions) H[0] += 0.2;
  ceres::Solver::Options o = solver.SolverOptions();
  o.function_tolerance = 1e-15;
  o.gradient_tolerance = 1e-14;
  o.parameter_tolerance = 1e-14;
  o.max_num_iterations = 200;
  const SolveReport r = solver.Solve(o, &window.problem());
  ASSERT_TRUE(r.usable()) << r.message;
  for (int i = 1; i <= 30; ++i) {
    const SE3d L_pred = SE3d::FromArray(p.Motion(6 + i)) * L_e;
    EXPECT_LT(
        (L_pred.translation() - (L_last.translation() + i * d_true)).norm(),
        1e-6)
        << "frame " << 6 + i;
    EXPECT_LT(L_pred.rotation().angularDistance(L_last.rotation()), 1e-6);
  }
  // Directed: the estimated blocks did not move.
  EXPECT_LT((SE3d::FromArray(anchor.H_last).translation() -
             (L_last * L_e.inverse()).translation())
                .norm(),
            1e-12);
}

TEST(ConservativeAnchorTest, CapsTheStepAndRefreshesFromTheSolvedEstimate) {
  PredictionConfig config;
  config.max_untrusted_step = 0.2;
  const SE3d L_e(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1, 1, 0.3));
  const SE3d H_prev;  // identity
  const SE3d H_last(Eigen::Quaterniond::Identity(), Eigen::Vector3d(3, 4, 0));
  const SE3d H_p = ConservativePreviousMotion(config, L_e, H_prev, H_last);
  const SE3d W = H_last * H_p.inverse();
  EXPECT_LT(W.rotation().angularDistance(Eigen::Quaterniond::Identity()),
            1e-12);
  EXPECT_LT((W.translation() - Eigen::Vector3d(0.12, 0.16, 0)).norm(), 1e-12);

  // Refresh: the estimated blocks change (an estimation stage), the
  // constant copy follows.
  Window window;
  double buffer[kPoseSize];
  PredictionAnchor a;
  a.object = 1;
  a.L_e = L_e;
  a.last_frame = 3;
  H_prev.ToArray(buffer);
  a.H_prev = window.AddBlock(
      {'h', 1, 2}, Module::kEstimation, 2, 7, buffer, SharedSE3Manifold());
  H_prev.ToArray(buffer);
  a.H_last = window.AddBlock(
      {'h', 1, 3}, Module::kEstimation, 3, 7, buffer, SharedSE3Manifold());
  ASSERT_TRUE(MakeConservativeAnchor(config, &window, &a));
  // Before: d = 0 (the unsolved H_f equals H_{f-1}): a standing prediction.
  EXPECT_LT((SE3d::FromArray(a.H_last) * SE3d::FromArray(a.H_prev).inverse())
                .translation()
                .norm(),
            1e-12);
  const SE3d solved(Eigen::Quaterniond::Identity(),
                    Eigen::Vector3d(0.05, 0, 0));
  solved.ToArray(a.H_last);
  RefreshConservativeAnchor(config, a);
  const SE3d W2 =
      SE3d::FromArray(a.H_last) * SE3d::FromArray(a.H_prev).inverse();
  EXPECT_LT((W2.translation() - Eigen::Vector3d(0.05, 0, 0)).norm(), 1e-12);
  // The estimated H_{f-1} is untouched.
  EXPECT_LT(SE3d::FromArray(a.H_prev_estimate).translation().norm(), 1e-15);
}

}  // namespace
}  // namespace dynojepp

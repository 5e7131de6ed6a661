#include "dynojepp/prediction/object_predictor.h"

#include <cmath>
#include <random>

#include "ceres/ceres.h"
#include "dynojepp/geometry/se2.h"
#include "dynojepp/geometry/se3_manifold.h"
#include "dynojepp/graph/directed_solver.h"
#include "dynojepp/graph/flow_policy.h"
#include "dynojepp/map/esdf.h"
#include "dynojepp/map/synthetic_maps.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

// An object driving a unicycle arc at constant (v, w): its true poses.
SE3d TruePose(const Eigen::Vector3d& start, double v, double w, double t) {
  const double th = start[2] + w * t;
  const double x = std::abs(w) < 1e-12
                       ? start[0] + v * t * std::cos(start[2])
                       : start[0] + v / w * (std::sin(th) - std::sin(start[2]));
  const double y = std::abs(w) < 1e-12
                       ? start[1] + v * t * std::sin(start[2])
                       : start[1] - v / w * (std::cos(th) - std::cos(start[2]));
  return FromPlanar(x, y, th);
}

struct PredictionFixture {
  Window window;
  DirectedSolver solver;
  PredictionAnchor anchor;
};

// Anchors H_{f-1}, H_f (estimation blocks) of an object whose embedded frame
// L_e is its pose at frame 0 (so H_t = L_t L_e^{-1}).
void AddAnchors(const std::vector<SE3d>& L, int f, PredictionFixture* s) {
  const SE3d L_e(Eigen::Quaterniond::Identity(), L[0].translation());
  s->anchor.object = 4;
  s->anchor.L_e = L_e;
  s->anchor.last_frame = f;
  s->anchor.radius = 0.3;
  double buffer[kPoseSize];
  (L[f - 1] * L_e.inverse()).ToArray(buffer);
  s->anchor.H_prev = s->window.AddBlock({'h', 4, f - 1},
                                        Module::kEstimation,
                                        f - 1,
                                        7,
                                        buffer,
                                        SharedSE3Manifold());
  (L[f] * L_e.inverse()).ToArray(buffer);
  s->anchor.H_last = s->window.AddBlock(
      {'h', 4, f}, Module::kEstimation, f, 7, buffer, SharedSE3Manifold());
}

ceres::Solver::Options Tight(const DirectedSolver& solver) {
  ceres::Solver::Options o = solver.SolverOptions();
  o.function_tolerance = 1e-15;
  o.gradient_tolerance = 1e-14;
  o.parameter_tolerance = 1e-14;
  o.max_num_iterations = 200;
  o.logging_type = ceres::SILENT;
  return o;
}

// In free space the prediction of a constant-velocity (constant body twist)
// object is its true future.
TEST(ObjectPredictorTest, ConstantVelocityObjectFollowsItsTrueFuture) {
  const double dt = 0.1, v = 0.8, w = 0.4;
  const Eigen::Vector3d start(1.0, 2.0, 0.3);
  std::vector<SE3d> L;
  for (int t = 0; t <= 40; ++t) L.push_back(TruePose(start, v, w, t * dt));
  PredictionFixture s;
  AddAnchors(L, 5, &s);
  // A perturbed warm start for some frames: the solve must fix it.
  std::map<int64_t, SE3d> warm;
  warm[7] = SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.3, 0, 0)) *
            L[7] * s.anchor.L_e.inverse();
  const ObjectPredictionBlocks p = AddObjectPrediction(
      PredictionConfig(),
      s.anchor,
      35,
      nullptr,
      warm,
      &s.window,
      MakeFlowAddFactorFn(FlowConfig::kDirected, &s.solver, &s.window));
  ASSERT_EQ(p.motions.size(), 30u);
  EXPECT_EQ(p.num_smoothing, 30);
  EXPECT_EQ(p.num_static_obstacle, 0);
  const SolveReport r = s.solver.Solve(Tight(s.solver), &s.window.problem());
  ASSERT_TRUE(r.usable()) << r.message;
  double worst = 0.0;
  for (int t = 6; t <= 35; ++t) {
    const SE3d L_pred = SE3d::FromArray(p.Motion(t)) * s.anchor.L_e;
    worst = std::max(worst, (L_pred.translation() - L[t].translation()).norm());
    worst = std::max(worst, L_pred.rotation().angularDistance(L[t].rotation()));
  }
  EXPECT_LT(worst, 1e-6);
}

TEST(ObjectPredictorTest, RollOutIsTheConstantVelocityOptimum) {
  const double dt = 0.1;
  std::vector<SE3d> L;
  for (int t = 0; t <= 12; ++t)
    L.push_back(TruePose(Eigen::Vector3d(0, 0, 1.0), 0.5, -0.7, t * dt));
  const SE3d L_e(Eigen::Quaterniond::Identity(), L[0].translation());
  const std::vector<SE3d> roll =
      RollOutMotion(L[1] * L_e.inverse(), L[2] * L_e.inverse(), 10);
  for (int i = 0; i < 10; ++i) {
    EXPECT_LT(((roll[i] * L_e).translation() - L[3 + i].translation()).norm(),
              1e-12);
  }
}

// An object heading into a wall: the predicted CoM stops at d_os from it and
// slides along it, instead of passing through.
TEST(ObjectPredictorTest, PredictedObjectsSlideAlongWalls) {
  OccupancyGrid grid = MakeEmptyGrid(10.0, 10.0);
  FillRectangle(&grid, 6.0, 0.0, 10.0, 10.0);  // a wall at x = 6
  const Esdf esdf(grid);
  const double dt = 0.1;
  // Heading 45 degrees towards the wall at 1 m/s.
  std::vector<SE3d> L;
  for (int t = 0; t <= 3; ++t)
    L.push_back(
        TruePose(Eigen::Vector3d(4.0, 2.0, M_PI / 4), 1.0, 0.0, t * dt));
  PredictionFixture s;
  AddAnchors(L, 2, &s);
  PredictionConfig config;
  const ObjectPredictionBlocks p = AddObjectPrediction(
      config,
      s.anchor,
      42,
      &esdf,
      {},
      &s.window,
      MakeFlowAddFactorFn(FlowConfig::kDirected, &s.solver, &s.window));
  ASSERT_EQ(p.motions.size(), 40u);
  EXPECT_EQ(p.num_static_obstacle, 40);
  const SolveReport r = s.solver.Solve(Tight(s.solver), &s.window.problem());
  ASSERT_TRUE(r.usable()) << r.message;
  const double d_os = 0.3 + config.static_margin + 0.5 * esdf.resolution();
  const Eigen::Vector3d last =
      (SE3d::FromArray(p.motions.back()) * s.anchor.L_e).translation();
  // Without the wall the CoM would end at x = 4 + 4.0 cos(45) = 6.9 (inside).
  EXPECT_LT(last.x(), 6.0 - d_os + 0.1);
  EXPECT_GT(last.y(), 3.5);  // kept moving along the wall (no wall: 4.97)
  double min_esdf = 1e9;
  for (double* H : p.motions) {
    const Eigen::Vector3d c = (SE3d::FromArray(H) * s.anchor.L_e).translation();
    min_esdf = std::min(min_esdf, esdf.Sample(c.x(), c.y()));
  }
  // Stated tolerance: the hinge is soft (weight 30 against the smoothing).
  EXPECT_GT(min_esdf, d_os - 0.1);
  // Directed: the estimated anchors did not move.
  EXPECT_LT((SE3d::FromArray(s.anchor.H_last).translation() -
             (L[2] * s.anchor.L_e.inverse()).translation())
                .norm(),
            1e-12);
}

// The same wall under `undirected`: the prediction's wall factors pull the
// (otherwise unconstrained) estimated anchors; under `directed` they stay.
TEST(ObjectPredictorTest, OnlyUndirectedPredictionMovesTheEstimate) {
  OccupancyGrid grid = MakeEmptyGrid(10.0, 10.0);
  FillRectangle(&grid, 6.0, 0.0, 10.0, 10.0);
  const Esdf esdf(grid);
  std::vector<SE3d> L;
  for (int t = 0; t <= 3; ++t)
    L.push_back(TruePose(Eigen::Vector3d(4.0, 2.0, 0.0), 1.0, 0.0, t * 0.1));
  for (FlowConfig config : {FlowConfig::kDirected, FlowConfig::kUndirected}) {
    PredictionFixture s;
    AddAnchors(L, 2, &s);
    AddObjectPrediction(PredictionConfig(),
                        s.anchor,
                        40,
                        &esdf,
                        {},
                        &s.window,
                        MakeFlowAddFactorFn(config, &s.solver, &s.window));
    const SolveReport r = s.solver.Solve(Tight(s.solver), &s.window.problem());
    ASSERT_TRUE(r.usable()) << r.message;
    const double moved = (SE3d::FromArray(s.anchor.H_last).translation() -
                          (L[2] * s.anchor.L_e.inverse()).translation())
                             .norm();
    if (config == FlowConfig::kDirected) {
      EXPECT_LT(moved, 1e-12);
    } else {
      EXPECT_GT(moved, 1e-3) << "undirected prediction should pull H_f";
    }
  }
}

TEST(ObjectPredictorTest, RefusesEmptyOrDuplicatePredictions) {
  std::vector<SE3d> L(3, SE3d());
  PredictionFixture s;
  AddAnchors(L, 2, &s);
  const AddFactorFn add =
      MakeFlowAddFactorFn(FlowConfig::kDirected, &s.solver, &s.window);
  EXPECT_TRUE(AddObjectPrediction(
                  PredictionConfig(), s.anchor, 2, nullptr, {}, &s.window, add)
                  .motions.empty());
  EXPECT_EQ(AddObjectPrediction(
                PredictionConfig(), s.anchor, 5, nullptr, {}, &s.window, add)
                .motions.size(),
            3u);
  EXPECT_TRUE(AddObjectPrediction(
                  PredictionConfig(), s.anchor, 5, nullptr, {}, &s.window, add)
                  .motions.empty());
}

}  // namespace
}  // namespace dynojepp

namespace dynojepp {
namespace {

// Issue #6 (exp03_reactive, k = 96-105): a tightly turning object (0.8 m/s,
// 1.5 rad/s: a 0.53 m circle) next to a wall, its embedded frame far from
// the world origin. Only the smoothing chain constrains the predicted z,
// roll and pitch, and tilting the predicted circle out of the plane shrinks
// its footprint on the map (in the closed loop, k = 99, the SE(3) solve run
// to convergence tipped the chain over by 1.5 rad after 214 iterations).
// Predicted motions stay in the plane of the roll-out, and this solve (on
// the SE(3) manifold: NO_CONVERGENCE at 30 iterations, 10 rejected)
// converges within the joint step's 30-iteration cap.
TEST(ObjectPredictorTest, TurningObjectAtAWallStaysInThePlane) {
  OccupancyGrid grid = MakeEmptyGrid(25.0, 10.0);
  FillRectangle(&grid, 0.0, 8.2, 25.0, 10.0);  // a wall at y = 8.2
  const Esdf esdf(grid);
  const double dt = 0.1;
  // The estimated motions are slightly out of the plane (0.02-0.03 rad, as
  // in the closed loop), which is what lets the solve start tilting.
  const SE3d tilt(Eigen::Quaterniond(Eigen::AngleAxisd(
                      0.03, Eigen::Vector3d(1.0, 0.5, 0.0).normalized())),
                  Eigen::Vector3d::Zero());
  std::vector<SE3d> L;
  for (int t = 0; t <= 3; ++t)
    L.push_back(TruePose(Eigen::Vector3d(18.0, 7.3, M_PI), 0.8, -1.5, t * dt) *
                tilt);
  PredictionFixture s;
  AddAnchors(L, 2, &s);
  PredictionConfig config;
  config.map_aware_turns = false;  // the plain constant-twist chain
  config.planar_motion = true;
  const ObjectPredictionBlocks p = AddObjectPrediction(
      config,
      s.anchor,
      32,
      &esdf,
      {},
      &s.window,
      MakeFlowAddFactorFn(FlowConfig::kDirected, &s.solver, &s.window));
  ASSERT_EQ(p.motions.size(), 30u);
  std::vector<SE3d> initial;
  for (double* H : p.motions) initial.push_back(SE3d::FromArray(H));
  ceres::Solver::Options o = s.solver.SolverOptions();
  o.max_num_iterations = 30;  // the joint step's cap and tolerances
  o.gradient_tolerance = 1e-8;
  o.logging_type = ceres::SILENT;
  const SolveReport r = s.solver.Solve(o, &s.window.problem());
  ASSERT_TRUE(r.usable()) << r.message;
  EXPECT_EQ(r.termination, ceres::CONVERGENCE) << r.BriefReport();
  // z and the tilt of each predicted pose L = H L_e against the roll-out's; and
  // the x-y did move (the wall pushed the chain).
  double max_tilt = 0.0, max_z = 0.0, max_xy = 0.0;
  for (size_t i = 0; i < p.motions.size(); ++i) {
    const SE3d L_pred = SE3d::FromArray(p.motions[i]) * s.anchor.L_e;
    const SE3d L_init = initial[i] * s.anchor.L_e;
    const Eigen::Vector3d up = L_pred.rotation() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d up0 = L_init.rotation() * Eigen::Vector3d::UnitZ();
    // (The tilt from the world z axis; a yaw change turns the up vector.)
    max_tilt = std::max(max_tilt,
                        std::abs(std::acos(std::min(1.0, up.z())) -
                                 std::acos(std::min(1.0, up0.z()))));
    const Eigen::Vector3d d = L_pred.translation() - L_init.translation();
    max_z = std::max(max_z, std::abs(d.z()));
    max_xy = std::max(max_xy, d.head<2>().norm());
  }
  EXPECT_LT(max_tilt, 1e-6);
  EXPECT_LT(max_z, 1e-9);
  EXPECT_GT(max_xy, 0.05);
}

}  // namespace
}  // namespace dynojepp

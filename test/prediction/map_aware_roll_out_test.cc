#include "dynojepp/prediction/map_aware_roll_out.h"

#include <cmath>

#include "ceres/ceres.h"
#include "dynojepp/geometry/se2.h"
#include "dynojepp/geometry/se3_manifold.h"
#include "dynojepp/graph/directed_solver.h"
#include "dynojepp/graph/flow_policy.h"
#include "dynojepp/map/synthetic_maps.h"
#include "dynojepp/prediction/object_predictor.h"
#include "dynojepp/prediction/turn_end_smoothing_factor.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

constexpr int kHorizon = 30;
constexpr double kDt = 0.1;

// A warehouse junction like exp07's: aisle A1 (free for 6.0 < y < 8.2)
// crossed by a cross aisle (free for 10.8 < x < 13.2), shelving elsewhere
// between y = 4 and y = 10.
OccupancyGrid JunctionGrid() {
  OccupancyGrid grid = MakeEmptyGrid(24.0, 14.0);
  FillRectangle(&grid, 0.0, 8.2, 10.8, 10.0);
  FillRectangle(&grid, 13.2, 8.2, 24.0, 10.0);
  FillRectangle(&grid, 0.0, 4.0, 10.8, 6.0);
  FillRectangle(&grid, 13.2, 4.0, 24.0, 6.0);
  return grid;
}

// Two poses of an object driving the unicycle arc (v, w) that ends at
// `pose` (x, y, theta), and L_e = its first pose's position.
struct Anchor {
  SE3d L_e, H_prev, H_last;
};
Anchor MakeAnchor(const Eigen::Vector3d& pose, double v, double w) {
  const SE3d L_last = FromPlanar(pose[0], pose[1], pose[2]);
  // One step of the exact arc: body displacement and rotation.
  const double dth = w * kDt;
  const double ds = v * kDt;
  const Eigen::Vector3d t_body =
      std::abs(dth) < 1e-12
          ? Eigen::Vector3d(ds, 0, 0)
          : Eigen::Vector3d(
                ds / dth * std::sin(dth), ds / dth * (1 - std::cos(dth)), 0);
  const SE3d D(
      Eigen::Quaterniond(Eigen::AngleAxisd(dth, Eigen::Vector3d::UnitZ())),
      t_body);
  const SE3d L_prev = L_last * D.inverse();
  Anchor a;
  a.L_e = SE3d(Eigen::Quaterniond::Identity(),
               (L_prev * D.inverse()).translation());
  a.H_prev = L_prev * a.L_e.inverse();
  a.H_last = L_last * a.L_e.inverse();
  return a;
}

double MinClearance(const Esdf& esdf,
                    const SE3d& L_e,
                    const std::vector<SE3d>& motions) {
  double m = 1e9;
  for (const SE3d& H : motions) {
    const Eigen::Vector3d c = H * L_e.translation();
    m = std::min(m, esdf.Sample(c.x(), c.y()));
  }
  return m;
}

double DOs(const Esdf& esdf) {
  return 0.3 + PredictionConfig().static_margin + 0.5 * esdf.resolution();
}

MapAwareRollOut RollOut(const Esdf& esdf, const Anchor& a) {
  const PredictionConfig c;
  return RollOutMotionRespectingMap(esdf,
                                    a.L_e,
                                    a.H_prev,
                                    a.H_last,
                                    kHorizon,
                                    DOs(esdf),
                                    c.max_predicted_turn,
                                    c.max_free_run);
}

// In open space (no wall within reach, turning less than half a turn) the
// map-aware roll-out is the constant-twist one, bit for bit.
TEST(MapAwareRollOutTest, OpenSpaceIsTheConstantTwistExactly) {
  const Esdf esdf(MakeEmptyGrid(30.0, 30.0));
  for (double w : {0.0, 0.4, -0.9}) {
    const Anchor a = MakeAnchor(Eigen::Vector3d(12.0, 12.0, 0.7), 0.8, w);
    const MapAwareRollOut m = RollOut(esdf, a);
    EXPECT_EQ(m.turn_end, -1);
    const std::vector<SE3d> old = RollOutMotion(a.H_prev, a.H_last, kHorizon);
    ASSERT_EQ(m.motions.size(), old.size());
    for (size_t i = 0; i < old.size(); ++i) {
      double x[7], y[7];
      m.motions[i].ToArray(x);
      old[i].ToArray(y);
      for (int j = 0; j < 7; ++j) EXPECT_EQ(x[j], y[j]);
    }
  }
}

// An object turning from the cross aisle into the aisle (heading -150 deg,
// turning right at 1.2 rad/s, 0.6 m/s): the constant twist is a 0.5 m
// circle that turns it around; the map-aware roll-out stays in free space
// and ends driving west down the aisle.
TEST(MapAwareRollOutTest, TurnIntoAisleEndsAlongTheAisle) {
  const Esdf esdf(JunctionGrid());
  const Anchor a =
      MakeAnchor(Eigen::Vector3d(11.9, 7.4, -150.0 * M_PI / 180), 0.6, -1.2);
  // Precondition: the constant twist turns by 3.6 rad, past pi, on a circle
  // that ends back near the start.
  ASSERT_GT(kHorizon * 1.2 * kDt, M_PI);
  const std::vector<SE3d> old = RollOutMotion(a.H_prev, a.H_last, kHorizon);
  ASSERT_LT(
      ((old.back() * a.L_e).translation() - (a.H_last * a.L_e).translation())
          .norm(),
      1.0);
  const MapAwareRollOut m = RollOut(esdf, a);
  ASSERT_GE(m.turn_end, 0);
  EXPECT_GE(MinClearance(esdf, a.L_e, m.motions), DOs(esdf));
  // From the turn end on the object does not rotate and moves straight.
  const Eigen::Vector3d end = ToPlanar(m.motions.back() * a.L_e);
  const Eigen::Vector3d before = ToPlanar(m.motions[kHorizon - 2] * a.L_e);
  EXPECT_NEAR(WrapAngle(end[2] - before[2]), 0.0, 1e-12);
  const double heading =
      std::atan2(end[1] - before[1], end[0] - before[0]) * 180 / M_PI;
  EXPECT_GT(std::abs(heading), 180.0 - 12.0) << heading;  // west
  EXPECT_LT(end.x(), 11.9 - 1.2);
  EXPECT_GT(end.y(), 6.0 + DOs(esdf));
  EXPECT_LT(end.y(), 8.2 - DOs(esdf));
}

// An object in the aisle drifting towards its wall (turning left at
// 0.4 rad/s, less than half a turn over the horizon): the constant twist
// runs into the shelving; the map-aware roll-out stops the turn in time.
TEST(MapAwareRollOutTest, TurnTowardsAWallStaysInFreeSpace) {
  const Esdf esdf(JunctionGrid());
  const Anchor a = MakeAnchor(Eigen::Vector3d(5.0, 7.2, 0.1), 0.8, 0.4);
  const std::vector<SE3d> old = RollOutMotion(a.H_prev, a.H_last, kHorizon);
  ASSERT_LT(MinClearance(esdf, a.L_e, old), 0.0);  // through the shelving
  const MapAwareRollOut m = RollOut(esdf, a);
  ASSERT_GE(m.turn_end, 0);
  EXPECT_GE(MinClearance(esdf, a.L_e, m.motions), DOs(esdf));
  // Still the constant twist until the turn end.
  for (int i = 0; i < m.turn_end; ++i) {
    EXPECT_LT((m.motions[i].translation() - old[i].translation()).norm(), 1e-9);
  }
}

// Straight at a wall: no turn end helps; the constant twist is kept (the
// static obstacle factors handle it, object_predictor_test).
TEST(MapAwareRollOutTest, StraightAtAWallKeepsTheConstantTwist) {
  const Esdf esdf(JunctionGrid());
  const Anchor a = MakeAnchor(Eigen::Vector3d(5.0, 7.0, M_PI / 2), 0.8, 0.0);
  const MapAwareRollOut m = RollOut(esdf, a);
  EXPECT_EQ(m.turn_end, -1);
  const std::vector<SE3d> old = RollOutMotion(a.H_prev, a.H_last, kHorizon);
  for (int i = 0; i < kHorizon; ++i)
    EXPECT_EQ(m.motions[i].translation(), old[i].translation());
}

struct Fixture {
  Window window;
  DirectedSolver solver;
  PredictionAnchor anchor;
};

void AddAnchorBlocks(const Anchor& a, Fixture* s) {
  s->anchor.object = 2;
  s->anchor.L_e = a.L_e;
  s->anchor.last_frame = 10;
  s->anchor.radius = 0.3;
  double buffer[kPoseSize];
  a.H_prev.ToArray(buffer);
  s->anchor.H_prev = s->window.AddBlock(
      {'h', 2, 9}, Module::kEstimation, 9, 7, buffer, SharedSE3Manifold());
  a.H_last.ToArray(buffer);
  s->anchor.H_last = s->window.AddBlock(
      {'h', 2, 10}, Module::kEstimation, 10, 7, buffer, SharedSE3Manifold());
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

// The factor graph AddObjectPrediction builds has the map-aware roll-out as
// its optimum (directed: the estimated anchors do not move).
TEST(MapAwareRollOutTest, PredictionGraphOptimumIsTheMapAwareRollOut) {
  const Esdf esdf(JunctionGrid());
  const Anchor a =
      MakeAnchor(Eigen::Vector3d(11.9, 7.4, -150.0 * M_PI / 180), 0.6, -1.2);
  Fixture s;
  AddAnchorBlocks(a, &s);
  const ObjectPredictionBlocks p = AddObjectPrediction(
      PredictionConfig(),
      s.anchor,
      10 + kHorizon,
      &esdf,
      {},
      &s.window,
      MakeFlowAddFactorFn(FlowConfig::kDirected, &s.solver, &s.window));
  const MapAwareRollOut m = RollOut(esdf, a);
  ASSERT_GE(m.turn_end, 0);
  EXPECT_EQ(p.turn_end, m.turn_end);
  // Start the solve away from the optimum.
  for (double* H : p.motions) H[0] += 0.2;
  const SolveReport r = s.solver.Solve(Tight(s.solver), &s.window.problem());
  ASSERT_TRUE(r.usable()) << r.message;
  for (int i = 0; i < kHorizon; ++i) {
    EXPECT_LT((SE3d::FromArray(p.motions[i]).translation() -
               m.motions[i].translation())
                  .norm(),
              1e-6)
        << i;
  }
  EXPECT_EQ(SE3d::FromArray(s.anchor.H_last).translation(),
            a.H_last.translation());
}

// A turn end decided on unsolved anchors is re-decided by RefreshPrediction
// once the estimate is in: factors swapped, values re-initialised.
TEST(MapAwareRollOutTest, RefreshPredictionRedecidesTheTurnEnd) {
  const Esdf esdf(JunctionGrid());
  const Anchor a =
      MakeAnchor(Eigen::Vector3d(11.9, 7.4, -150.0 * M_PI / 180), 0.6, -1.2);
  Fixture s;
  AddAnchorBlocks(a, &s);
  // Unsolved: H_f initialised as H_{f-1} (a standing object).
  a.H_prev.ToArray(s.anchor.H_last);
  const AddFactorFn add =
      MakeFlowAddFactorFn(FlowConfig::kDirected, &s.solver, &s.window);
  const PredictionConfig config;
  ObjectPredictionBlocks p = AddObjectPrediction(
      config, s.anchor, 10 + kHorizon, &esdf, {}, &s.window, add);
  EXPECT_EQ(p.turn_end, -1);
  const int factors = s.window.NumFactors();
  a.H_last.ToArray(s.anchor.H_last);  // the "estimation stage"
  RefreshPrediction(config, &esdf, s.anchor, &s.window, add, &p);
  const MapAwareRollOut m = RollOut(esdf, a);
  ASSERT_GE(m.turn_end, 0);
  EXPECT_EQ(p.turn_end, m.turn_end);
  EXPECT_EQ(s.window.NumFactors(), factors);
  for (int i = 0; i < kHorizon; ++i) {
    EXPECT_LT((SE3d::FromArray(p.motions[i]).translation() -
               m.motions[i].translation())
                  .norm(),
              1e-12);
  }
  const SolveReport r = s.solver.Solve(Tight(s.solver), &s.window.problem());
  ASSERT_TRUE(r.usable()) << r.message;
  EXPECT_LT((SE3d::FromArray(p.motions.back()).translation() -
             m.motions.back().translation())
                .norm(),
            1e-6);
}

}  // namespace
}  // namespace dynojepp

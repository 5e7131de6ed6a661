// Estimator::ObjectCentre against the simulator's ground truth: the object
// frame of sim/dynamic_object.h is at the cylinder's centre.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <string>
#include <vector>

#include "dynojepp/estimation/estimator.h"
#include "dynojepp/map/occupancy_grid.h"
#include "dynojepp/sim/run_controllers.h"
#include "dynojepp/sim/scenario.h"
#include "dynojepp/sim/simulator.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

struct CentreErrors {
  std::vector<double> centre;    // |ObjectCentreInWorld - truth|, ground plane
  std::vector<double> l_e;       // |t(ObjectPose) - truth|: the old anchor
  std::vector<double> residual;  // fit RMS
  std::vector<double> centre_circle;      // frames with a circle fit
  std::vector<double> centre_degenerate;  // flat-face / few-points frames
  int circle = 0, flat = 0, few = 0;
};

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}
double Max(const std::vector<double>& v) {
  return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
}

// The ego stands still at the scenario's start (its camera looking down the
// aisle) while the objects pass; the estimator runs on the measurements.
CentreErrors RunStandingEgo(const std::string& scenario_name, int frames) {
  OccupancyGrid map;
  const sim::Scenario scenario =
      sim::LoadScenario(std::string(DYNOJEPP_SOURCE_DIR) + "/data/scenarios/" +
                            scenario_name + ".yaml",
                        &map);
  sim::Simulator simulator(scenario.config, map);
  Estimator estimator(sim::EstimatorOptionsFor(scenario.config));
  CentreErrors out;
  for (int k = 0; k < frames; ++k) {
    const sim::Frame& frame = simulator.frame();
    const Status s = estimator.AddFrame(
        sim::ToEstimatorInput(frame, scenario.config.camera.depth_sigma));
    EXPECT_TRUE(s.ok()) << s.message();
    for (const sim::ObjectGroundTruth& truth :
         simulator.ground_truth().back().objects) {
      double radius = 0.0;
      for (const sim::ObjectSpec& o : scenario.config.objects)
        if (o.id == truth.object_id) radius = o.radius;
      const Result<Eigen::Vector3d> c =
          estimator.ObjectCentreInWorld(truth.object_id, k, radius);
      const Result<SE3d> L = estimator.ObjectPose(truth.object_id, k);
      const Result<SE3d> X = estimator.Pose(k);
      if (!c.ok() || !L.ok() || !X.ok()) continue;
      // In the robot's body frame (estimated vs true): what avoidance needs,
      // and free of the ego's own odometry drift (no GPS in these scenarios:
      // ~0.05 rad of yaw drift after 100 frames is 0.4 m at 9 m).
      const SE3d& X_true = simulator.ground_truth().back().T_world_body;
      const Eigen::Vector2d t =
          (X_true.inverse() * truth.T_world_object.translation()).head<2>();
      const Eigen::Vector2d c_body = (X->inverse() * *c).head<2>();
      const Eigen::Vector2d L_body =
          (X->inverse() * L->translation()).head<2>();
      out.centre.push_back((c_body - t).norm());
      out.l_e.push_back((L_body - t).norm());
      const ObjectCentreInBody b =
          estimator.ObjectCentre(truth.object_id, radius).value();
      out.residual.push_back(b.fit.rms);
      (b.fit.degenerate ? out.centre_degenerate : out.centre_circle)
          .push_back(out.centre.back());
      out.circle += b.fit.model == ObjectCentreModel::kCircle;
      out.flat += b.fit.model == ObjectCentreModel::kFlatFace;
      out.few += b.fit.model == ObjectCentreModel::kFewPoints;
    }
    simulator.Step(sim::EgoCommand::Velocity(0.0, 0.0));
  }
  std::cout << scenario_name << ": " << out.centre.size()
            << " object-frames; centre error median " << Median(out.centre)
            << " m, max " << Max(out.centre) << " m; L_e (old anchor) median "
            << Median(out.l_e) << " m, max " << Max(out.l_e)
            << " m; circle-fit frames max " << Max(out.centre_circle)
            << " m, degenerate frames max " << Max(out.centre_degenerate)
            << " m; fit RMS median " << Median(out.residual)
            << " m; models circle/flat/few " << out.circle << "/" << out.flat
            << "/" << out.few << "\n";
  return out;
}

// Bounds: the median centre error is below r/6 and every frame with a
// circle fit below r/3, while the old anchor (L_e, the first view's
// centroid) is off by more than r/2 in the median, so the bounds
// discriminate. Frames with a degenerate fit (the first few of a keyframe:
// 3-9 points of a patch) are only reported: exp10's object emerges from
// behind a shelf, so its first visible patch is seen edge-on and the
// "radius away from the sensor" fallback puts the centre ~r off (measured:
// up to 0.58 m at r = 0.45 over 5 frames).
void ExpectCentreBounds(const CentreErrors& e, double r) {
  ASSERT_GE(e.centre.size(), 30u);
  ASSERT_GE(e.centre_circle.size(), 30u);
  EXPECT_LT(Median(e.centre), r / 6);
  EXPECT_LT(Max(e.centre_circle), r / 3);
  EXPECT_GT(Median(e.l_e), r / 2);
}

// exp10: a large object (r = 0.45 m) crossing 9 m in front of the ego.
TEST(ObjectCentreEstimator, CrossingObjectCentreMatchesTheTruth) {
  ExpectCentreBounds(RunStandingEgo("exp10_wait_crossing", 220), 0.45);
}

// exp03: a head-on object (r = 0.3 m), only its front visible.
TEST(ObjectCentreEstimator, HeadOnObjectCentreMatchesTheTruth) {
  ExpectCentreBounds(RunStandingEgo("exp03_head_on", 120), 0.3);
}

}  // namespace
}  // namespace dynojepp

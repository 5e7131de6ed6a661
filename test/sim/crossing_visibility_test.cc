// exp04_crossing is a crossing the ego can react to (issue #6): a robot that
// drives the reference route blind is hit by the crossing object, and the
// object is well observed by the simulated camera (enough non-collinear
// points to estimate its motion, prediction/track_gate.h) for seconds before
// the hit, well inside the 87 degree field of view.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "dynojepp/estimation/estimator.h"
#include "dynojepp/prediction/track_gate.h"
#include "dynojepp/sim/route_controller.h"
#include "dynojepp/sim/scenario.h"
#include "dynojepp/sim/simulator.h"
#include "gtest/gtest.h"
#include "test/sim/test_grids.h"

namespace dynojepp {
namespace sim {
namespace {

struct CrossingRun {
  EpisodeSummary summary;
  int collision_frame = -1;
  int first_seen = -1;             // first frame with any object point
  int first_trusted = -1;          // first frame TrackGate trusts the motion
  int well_observed_frames = 0;    // before the collision
  double bearing_at_trust = 0.0;   // rad, object centre in the body frame
  double distance_at_trust = 0.0;  // m, ego centre to object centre
  double max_bearing_seen = 0.0;   // rad, over the well-observed frames
};

FrameInput GateInput(const Frame& f) {
  FrameInput in;
  in.frame = f.k;
  for (const ObjectPointMeasurement& m : f.object_points) {
    PointObservation o;
    o.object_id = m.object_id;
    o.track_id = m.track_id;
    o.p_camera = m.p_camera;
    in.points.push_back(o);
  }
  return in;
}

CrossingRun RunBlind(const std::string& path) {
  OccupancyGrid map;
  const Scenario s = LoadScenario(path, &map);
  Simulator sim(s.config, map);
  RouteController controller(&sim, ScenarioRoute(s), 0.7);
  TrackGate gate;
  CrossingRun run;
  const bool verbose = std::getenv("DYNOJEPP_VERBOSE") != nullptr;
  while (sim.status() == EpisodeStatus::kRunning) {
    const Frame& f = sim.frame();
    gate.Observe(GateInput(f));
    const GroundTruthFrame& gt = sim.ground_truth().back();
    if (!f.object_points.empty() && run.first_seen < 0) run.first_seen = f.k;
    if (!gt.objects.empty()) {
      const PlanarPose& e = gt.ego_pose;
      const PlanarPose& o = gt.objects[0].pose;
      const double bearing = std::remainder(
          std::atan2(o.y - e.y, o.x - e.x) - e.theta, 2.0 * M_PI);
      const double distance = std::hypot(o.x - e.x, o.y - e.y);
      const bool trusted = gate.Trusted(1, f.k);
      if (gate.LastFrameWellObserved(1) && gate.LastObservedFrame(1) == f.k) {
        ++run.well_observed_frames;
        run.max_bearing_seen =
            std::max(run.max_bearing_seen, std::abs(bearing));
      }
      if (trusted && run.first_trusted < 0) {
        run.first_trusted = f.k;
        run.bearing_at_trust = bearing;
        run.distance_at_trust = distance;
      }
      if (verbose) {
        std::printf(
            "k %3d ego %.2f %.2f object %.2f %.2f bearing %6.1f deg "
            "distance %.2f points %zu run %d\n",
            f.k,
            e.x,
            e.y,
            o.x,
            o.y,
            bearing * 180.0 / M_PI,
            distance,
            f.object_points.size(),
            gate.WellObservedFrames(1));
      }
    }
    sim.Step(controller.Compute(f));
  }
  run.summary = sim.summary();
  run.collision_frame = run.summary.steps;
  return run;
}

TEST(CrossingVisibilityTest, Exp04ObjectIsWellObservedLongBeforeTheCrossing) {
  const CrossingRun run =
      RunBlind(testing::ScenarioDir() + "/exp04_crossing.yaml");
  // A real crossing: the blind route follower is hit by the object.
  ASSERT_EQ(run.summary.status, EpisodeStatus::kObjectCollision);
  EXPECT_EQ(run.summary.colliding_object_id, 1);
  ASSERT_GE(run.first_trusted, 0) << "the object's motion is never trusted";
  // Trusted (three consecutive well-observed frames) at least 3 s before the
  // hit, by then more than 2.5 m away, and not at the edge of the 87 degree
  // field of view (+-43.5 degrees): the old scenario had the object on a
  // constant bearing of 45 degrees, seen 2 frames at 0.9 m.
  const double dt = 0.1;
  EXPECT_GE((run.collision_frame - run.first_trusted) * dt, 3.0)
      << "trusted at frame " << run.first_trusted << ", hit at "
      << run.collision_frame;
  EXPECT_GT(run.distance_at_trust, 2.5);
  EXPECT_LT(std::abs(run.bearing_at_trust), 35.0 * M_PI / 180.0);
  EXPECT_GE(run.well_observed_frames, 30);
}

}  // namespace
}  // namespace sim
}  // namespace dynojepp

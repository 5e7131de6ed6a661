#include "dynojepp/sim/reactive_avoidance.h"

#include <cmath>
#include <limits>
#include <random>

#include "dynojepp/sim/collision.h"
#include "dynojepp/map/map_io.h"
#include "dynojepp/sim/object_agent.h"
#include "gtest/gtest.h"
#include "test/sim/test_grids.h"

namespace dynojepp {
namespace sim {
namespace {

struct Encounter {
  double max_lateral = 0.0;  // largest |y - 13.6| of the object
  double min_gap = 1e9;      // smallest footprint gap to the ego
  double final_x = 0.0;
  bool ever_sensed = false;
};

// The object drives west along aisle A3 (y = 13.6); a scripted ego drives
// east at 0.5 m/s on the line y = ego_y.
Encounter RunEncounter(ObjectBehaviour behaviour,
                       double ego_y,
                       const OccupancyGrid& grid) {
  ObjectSpec spec;
  spec.behaviour = behaviour;
  spec.speed = 0.8;
  spec.waypoints = {{19.0, 13.6, 0.0}, {3.0, 13.6, 0.0}};
  ObjectAgent agent(spec);
  Encounter e;
  const double dt = 0.1;
  for (int k = 0; k < 300; ++k) {
    EgoView ego;
    ego.position = Eigen::Vector2d(std::min(5.0 + 0.05 * k, 20.0), ego_y);
    ego.velocity = Eigen::Vector2d(0.5, 0.0);
    ego.radius = 0.3;
    agent.Apply(agent.ComputeCommand(k * dt, dt, ego, grid), dt);
    e.ever_sensed = e.ever_sensed || agent.sensed_ego();
    const ObjectState& s = agent.state();
    e.max_lateral = std::max(e.max_lateral, std::abs(s.pose.y - 13.6));
    e.min_gap = std::min(
        e.min_gap,
        (Eigen::Vector2d(s.pose.x, s.pose.y) - ego.position).norm() - 0.6);
    EXPECT_FALSE(DiscHitsOccupied(grid, s.pose.x, s.pose.y, spec.radius))
        << "object in a wall at " << s.pose.x << " " << s.pose.y;
    e.final_x = s.pose.x;
  }
  return e;
}

TEST(ReactiveAvoidanceTest, ReactiveObjectDeviatesWhenTheEgoComesHeadOn) {
  const OccupancyGrid grid =
      LoadOccupancyGrid(testing::WarehouseYaml());
  const Encounter path = RunEncounter(ObjectBehaviour::kPath, 13.6, grid);
  const Encounter reactive =
      RunEncounter(ObjectBehaviour::kReactive, 13.6, grid);
  // The path follower ignores the ego and drives through it.
  EXPECT_LT(path.max_lateral, 1e-9);
  EXPECT_LT(path.min_gap, -0.5);
  EXPECT_FALSE(path.ever_sensed);
  // The reactive one senses it, steps aside and keeps clear.
  EXPECT_TRUE(reactive.ever_sensed);
  EXPECT_GT(reactive.max_lateral, 0.3);
  EXPECT_GT(reactive.min_gap, 0.0);
  // ... and still gets to its goal.
  EXPECT_LT(reactive.final_x, 3.1);
}

TEST(ReactiveAvoidanceTest, KeepsRightInASymmetricEncounter) {
  // Exactly head-on in open space: the side bias picks the agent's right.
  const OccupancyGrid grid = testing::EmptyGrid(200, 200, 0.05);
  AgentView agent;
  agent.position = Eigen::Vector2d(6, 5);
  agent.desired_velocity = Eigen::Vector2d(-0.8, 0);  // driving west
  agent.max_speed = 0.8;
  EgoView ego;
  ego.position = Eigen::Vector2d(3.5, 5);
  ego.velocity = Eigen::Vector2d(0.5, 0);
  const Avoidance a =
      AvoidingVelocity(agent, ego, grid, ReactiveAvoidanceParams());
  EXPECT_TRUE(a.sensed);
  EXPECT_EQ(a.side, -1);
  const Eigen::Vector2d u = a.velocity;
  EXPECT_GT(u.y(), 0.05);  // right of a west-bound agent is north
  EXPECT_LE(u.norm(), 0.8 + 1e-12);
}

TEST(ReactiveAvoidanceTest, NoReactionWithoutLineOfSightOrOutOfRange) {
  const OccupancyGrid grid =
      LoadOccupancyGrid(testing::WarehouseYaml());
  AgentView agent;
  agent.position = Eigen::Vector2d(6, 13.6);  // aisle A3
  agent.desired_velocity = Eigen::Vector2d(-0.8, 0);
  agent.sensing_range = 4.0;
  EgoView behind_shelf;
  behind_shelf.position = Eigen::Vector2d(5, 10.3);  // aisle A2, behind R3
  EXPECT_FALSE(SensesEgo(agent, behind_shelf, grid));
  EgoView far;
  far.position = Eigen::Vector2d(1.5, 13.6);
  EXPECT_FALSE(SensesEgo(agent, far, grid));
  EgoView near;
  near.position = Eigen::Vector2d(3.0, 13.6);
  EXPECT_TRUE(SensesEgo(agent, near, grid));
  // Without the ego in sight the velocity is the desired one (no walls within
  // reach of the aisle's centre line).
  const Eigen::Vector2d u =
      AvoidingVelocity(agent, behind_shelf, grid, ReactiveAvoidanceParams())
          .velocity;
  EXPECT_DOUBLE_EQ(u.x(), -0.8);
  EXPECT_DOUBLE_EQ(u.y(), 0.0);
}

TEST(ReactiveAvoidanceTest, TimeToCollisionMatchesAMarch) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  int finite = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::Vector2d r(u(rng), u(rng));
    const Eigen::Vector2d w(u(rng), u(rng));
    const double R = 0.8;
    const double ttc = TimeToCollision(r, w, R);
    // March in time steps of 1e-4 s up to 20 s.
    double marched = std::numeric_limits<double>::infinity();
    for (int i = 0; i <= 200000; ++i) {
      if ((r + w * (i * 1e-4)).norm() <= R) {
        marched = i * 1e-4;
        break;
      }
    }
    if (std::isinf(marched)) {
      EXPECT_TRUE(std::isinf(ttc) || ttc > 19.99) << ttc;
    } else {
      EXPECT_NEAR(ttc, marched, 1.1e-4);
      ++finite;
    }
  }
  EXPECT_GT(finite, 50);
}

}  // namespace
}  // namespace sim
}  // namespace dynojepp

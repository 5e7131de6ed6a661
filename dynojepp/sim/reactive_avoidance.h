// Reactive local avoidance of the simulated objects (paper Sec. VII-C: the
// objects "detect the ego robot and perform reactive local avoidance"): a
// small sampling velocity-obstacle agent in the style of RVO/ClearPath
// (van den Berg et al. 2008; Guy et al. 2009).
//
// Each step, when the agent senses the ego (within sensing_range, with line
// of sight against the map - a 360 degree LiDAR), it picks among candidate
// velocities u (speeds {0, 1/4, ..., 1} x max_speed, headings within +-90
// degrees of the desired velocity u_des in 7.5 degree steps, and u_des) the
// one of least
//   cost(u) = |u - u_des| + time_weight / ttc(u) + side_weight * left(u)
// where ttc(u) is the time until the discs (inflated by `margin`) touch if
// the agent moves with u and the ego keeps its velocity (infinite if never),
// and left(u) = max(0, cross(unit(u_des), u)) penalises passing on the left,
// so a symmetric head-on encounter resolves to the agent's right. Once the
// agent has swerved to one side it commits to it (candidates on the other
// side cost commit_weight more) until it loses sight of the ego, so that a
// diff-drive agent does not chatter between the two ways round. Velocities
// that would take the agent's body into a wall within wall_horizon seconds
// are discarded (standing still is always allowed). Without the ego in sight
// the agent keeps u_des.
#ifndef DYNOJEPP_SIM_REACTIVE_AVOIDANCE_H_
#define DYNOJEPP_SIM_REACTIVE_AVOIDANCE_H_

#include "Eigen/Core"
#include "dynojepp/map/occupancy_grid.h"

namespace dynojepp {
namespace sim {

struct ReactiveAvoidanceParams {
  double time_weight = 1.5;    // m/s * s: weight of 1 / time-to-collision
  double side_weight = 0.3;    // preference for passing on the right
  double commit_weight = 1.0;  // cost of switching sides mid-manoeuvre
  double margin = 0.25;        // m, extra clearance to the ego
  double wall_horizon = 1.0;   // s, look-ahead of the wall check
};

struct AgentView {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  Eigen::Vector2d desired_velocity = Eigen::Vector2d::Zero();
  double radius = 0.3;
  double max_speed = 1.0;
  double sensing_range = 4.0;
  // The side the agent is committed to: -1 right, +1 left, 0 none yet.
  int committed_side = 0;
};

struct EgoView {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();
  double radius = 0.3;
};

// True if the agent senses the ego: within range and with line of sight.
bool SensesEgo(const AgentView& agent,
               const EgoView& ego,
               const OccupancyGrid& grid);

// Time until two discs at relative position r (agent - ego) moving with
// relative velocity w touch (their distance equals radius_sum); 0 if they
// already overlap, +infinity if they never touch.
double TimeToCollision(const Eigen::Vector2d& r,
                       const Eigen::Vector2d& w,
                       double radius_sum);

struct Avoidance {
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();
  int side = 0;         // the side to keep committed to (see AgentView)
  bool sensed = false;  // the ego was sensed
};

// The velocity the agent chooses (see the file comment).
Avoidance AvoidingVelocity(const AgentView& agent,
                           const EgoView& ego,
                           const OccupancyGrid& grid,
                           const ReactiveAvoidanceParams& params);

}  // namespace sim
}  // namespace dynojepp

#endif  // DYNOJEPP_SIM_REACTIVE_AVOIDANCE_H_

// Reactive local avoidance of the simulated objects (paper Sec. VII-C): a
// small social-force agent (Helbing & Molnar 1995, with the anticipation of
// Zanlungo et al. 2011) that modifies the path follower's desired velocity
// when it senses the ego robot.
//
//   u      = v_ref * unit(carrot - p)                       desired velocity
//   r(t*)  = (p - p_ego) + (u - v_ego) t*,  t* = argmin |r| in [0, kHorizon]
//   gap    = |r(t*)| - (R + R_ego)
//   f_ego  = kEgoStrength exp(-gap / kEgoRange) (unit(r(t*)) + kSideBias
//   n_right) f_wall = kWallStrength exp(-(d_wall - R) / kWallRange) unit(p -
//   p_wall) u'     = u + f_ego + f_wall, |u'| <= speed
// n_right is the right-hand normal of u (agents keep right when meeting
// head-on, which breaks the symmetry of a head-on encounter); the side bias
// and the ego force act only while the ego is ahead (r . u < 0) or close.
// The ego is sensed only within sensing_range and with line of sight.
#ifndef DYNOJEPP_SIM_SOCIAL_FORCE_H_
#define DYNOJEPP_SIM_SOCIAL_FORCE_H_

#include "Eigen/Core"
#include "dynojepp/map/occupancy_grid.h"

namespace dynojepp {
namespace sim {

struct SocialForceParams {
  double horizon = 2.0;       // s, anticipation horizon
  double ego_strength = 1.2;  // m/s
  double ego_range = 0.4;     // m
  double side_bias = 0.8;
  double wall_strength = 0.6;   // m/s
  double wall_range = 0.1;      // m
  double wall_influence = 0.6;  // m, walls farther than this are ignored
};

struct AgentView {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  Eigen::Vector2d desired_velocity = Eigen::Vector2d::Zero();
  double radius = 0.3;
  double max_speed = 1.0;
  double sensing_range = 4.0;
};

struct EgoView {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();
  double radius = 0.3;
};

// The avoiding velocity u' of the agent (see the file comment).
Eigen::Vector2d SocialForceVelocity(const AgentView& agent,
                                    const EgoView& ego,
                                    const OccupancyGrid& grid,
                                    const SocialForceParams& params);

// True if the agent senses the ego: within range and with line of sight.
bool SensesEgo(const AgentView& agent,
               const EgoView& ego,
               const OccupancyGrid& grid);

}  // namespace sim
}  // namespace dynojepp

#endif  // DYNOJEPP_SIM_SOCIAL_FORCE_H_

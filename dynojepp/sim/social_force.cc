#include "dynojepp/sim/social_force.h"

#include <algorithm>
#include <cmath>

#include "dynojepp/sim/collision.h"
#include "dynojepp/sim/ray_cast.h"

namespace dynojepp {
namespace sim {

bool SensesEgo(const AgentView& agent,
               const EgoView& ego,
               const OccupancyGrid& grid) {
  if ((ego.position - agent.position).norm() > agent.sensing_range) {
    return false;
  }
  return !SegmentBlockedByMap(grid, agent.position, ego.position, 0.0);
}

Eigen::Vector2d SocialForceVelocity(const AgentView& agent,
                                    const EgoView& ego,
                                    const OccupancyGrid& grid,
                                    const SocialForceParams& params) {
  const Eigen::Vector2d u = agent.desired_velocity;
  Eigen::Vector2d out = u;
  if (SensesEgo(agent, ego, grid)) {
    const Eigen::Vector2d r0 = agent.position - ego.position;
    const Eigen::Vector2d w = u - ego.velocity;
    double t_star = 0.0;
    if (w.squaredNorm() > 1e-12) {
      t_star = std::clamp(-r0.dot(w) / w.squaredNorm(), 0.0, params.horizon);
    }
    const Eigen::Vector2d r = r0 + w * t_star;
    const double gap = r.norm() - (agent.radius + ego.radius);
    const double magnitude =
        params.ego_strength * std::exp(-std::max(gap, 0.0) / params.ego_range);
    Eigen::Vector2d away = r.norm() > 1e-9 ? Eigen::Vector2d(r / r.norm())
                                           : Eigen::Vector2d::Zero();
    const bool ego_ahead = r0.dot(u) < 0.0;
    if (ego_ahead && u.norm() > 1e-9) {
      const Eigen::Vector2d heading = u / u.norm();
      const Eigen::Vector2d right(heading.y(), -heading.x());
      away += params.side_bias * right;
    }
    if (ego_ahead || gap < agent.radius) out += magnitude * away;
  }
  double wall_x = 0.0;
  double wall_y = 0.0;
  const double d_wall = DistanceToOccupied(grid,
                                           agent.position.x(),
                                           agent.position.y(),
                                           params.wall_influence,
                                           &wall_x,
                                           &wall_y);
  if (d_wall < params.wall_influence && d_wall > 1e-9) {
    const Eigen::Vector2d away =
        (agent.position - Eigen::Vector2d(wall_x, wall_y)) / d_wall;
    out += params.wall_strength *
           std::exp(-std::max(d_wall - agent.radius, 0.0) / params.wall_range) *
           away;
  }
  const double speed = out.norm();
  if (speed > agent.max_speed) out *= agent.max_speed / speed;
  return out;
}

}  // namespace sim
}  // namespace dynojepp

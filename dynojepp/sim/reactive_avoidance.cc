#include "dynojepp/sim/reactive_avoidance.h"

#include <cmath>
#include <limits>

#include "Eigen/Geometry"
#include "dynojepp/sim/collision.h"
#include "dynojepp/sim/ray_cast.h"

namespace dynojepp {
namespace sim {
namespace {

constexpr int kSpeedLevels = 4;    // 1/4 ... 4/4 of max_speed, plus 0
constexpr int kHeadingSteps = 12;  // +-12 x 7.5 degrees
constexpr double kHeadingStep = 7.5 * M_PI / 180.0;
constexpr double kSideEpsilon = 1e-6;  // m/s, |cross| below this is straight

bool ReachesWall(const AgentView& agent,
                 const Eigen::Vector2d& u,
                 const OccupancyGrid& grid,
                 double horizon) {
  const double length = u.norm() * horizon;
  const int n = static_cast<int>(std::ceil(length / (0.5 * grid.resolution)));
  for (int i = 1; i <= n; ++i) {
    const Eigen::Vector2d p = agent.position + u * (horizon * i / n);
    if (DiscHitsOccupied(grid, p.x(), p.y(), agent.radius)) return true;
  }
  return false;
}

}  // namespace

bool SensesEgo(const AgentView& agent,
               const EgoView& ego,
               const OccupancyGrid& grid) {
  if ((ego.position - agent.position).norm() > agent.sensing_range) {
    return false;
  }
  return !SegmentBlockedByMap(grid, agent.position, ego.position, 0.0);
}

double TimeToCollision(const Eigen::Vector2d& r,
                       const Eigen::Vector2d& w,
                       double radius_sum) {
  const double c = r.squaredNorm() - radius_sum * radius_sum;
  if (c <= 0.0) return 0.0;
  const double a = w.squaredNorm();
  const double b = r.dot(w);
  if (a == 0.0 || b >= 0.0) return std::numeric_limits<double>::infinity();
  const double disc = b * b - a * c;
  if (disc <= 0.0) return std::numeric_limits<double>::infinity();
  return (-b - std::sqrt(disc)) / a;
}

Avoidance AvoidingVelocity(const AgentView& agent,
                           const EgoView& ego,
                           const OccupancyGrid& grid,
                           const ReactiveAvoidanceParams& params) {
  const Eigen::Vector2d& u_des = agent.desired_velocity;
  Avoidance out;
  out.velocity = u_des;
  if (!SensesEgo(agent, ego, grid)) return out;
  out.sensed = true;
  const double des_speed = u_des.norm();
  const double base = des_speed > 1e-9 ? std::atan2(u_des.y(), u_des.x()) : 0.0;
  const Eigen::Vector2d dir = des_speed > 1e-9
                                  ? Eigen::Vector2d(u_des / des_speed)
                                  : Eigen::Vector2d::Zero();
  const Eigen::Vector2d r = agent.position - ego.position;
  const double radius_sum = agent.radius + ego.radius + params.margin;

  auto cost = [&](const Eigen::Vector2d& u) {
    const double ttc = TimeToCollision(r, u - ego.velocity, radius_sum);
    double c = (u - u_des).norm();
    if (ttc <= 0.0) {
      // Already inside the margin: prefer velocities that open the gap.
      c += params.time_weight * 10.0 - 10.0 * u.dot(r.normalized());
    } else if (std::isfinite(ttc)) {
      c += params.time_weight / ttc;
    }
    const double left = dir.x() * u.y() - dir.y() * u.x();
    c += params.side_weight * std::max(0.0, left);
    if (agent.committed_side * left < -kSideEpsilon) c += params.commit_weight;
    return c;
  };

  Eigen::Vector2d best = Eigen::Vector2d::Zero();
  double best_cost = cost(best);
  auto consider = [&](const Eigen::Vector2d& u) {
    if (ReachesWall(agent, u, grid, params.wall_horizon)) return;
    const double c = cost(u);
    if (c < best_cost) {
      best_cost = c;
      best = u;
    }
  };
  if (des_speed <= agent.max_speed) consider(u_des);
  for (int s = 1; s <= kSpeedLevels; ++s) {
    const double speed = agent.max_speed * s / kSpeedLevels;
    for (int h = -kHeadingSteps; h <= kHeadingSteps; ++h) {
      const double a = base + h * kHeadingStep;
      consider(speed * Eigen::Vector2d(std::cos(a), std::sin(a)));
    }
  }
  out.velocity = best;
  out.side = agent.committed_side;
  if (out.side == 0) {
    const double left = dir.x() * best.y() - dir.y() * best.x();
    if (left > kSideEpsilon) out.side = 1;
    if (left < -kSideEpsilon) out.side = -1;
  }
  return out;
}

}  // namespace sim
}  // namespace dynojepp

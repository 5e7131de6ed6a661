#include "dynojepp/sim/path_follower.h"

#include <algorithm>
#include <cmath>

#include "dynojepp/geometry/se2.h"

namespace dynojepp {
namespace sim {
namespace {

Eigen::Vector2d At(const Waypoint& w) { return Eigen::Vector2d(w.x, w.y); }

}  // namespace

PathFollower::PathFollower(const ObjectSpec& spec)
    : spec_(spec), lookahead_(std::max(0.5, 2.0 * spec.radius)) {
  if (spec_.waypoints.size() < 2) finished_ = true;
}

double PathFollower::DistanceAlong(int i, double s, int j) const {
  const auto& w = spec_.waypoints;
  double d = (At(w[i + 1]) - At(w[i])).norm() - s;
  for (int k = i + 1; k < j; ++k) d += (At(w[k + 1]) - At(w[k])).norm();
  return std::max(0.0, d);
}

PathFollower::Guidance PathFollower::Update(const ObjectState& state,
                                            double t) {
  Guidance g;
  const auto& w = spec_.waypoints;
  const Eigen::Vector2d p(state.pose.x, state.pose.y);
  g.carrot = p;
  if (finished_ || t < spec_.start_delay) {
    g.standing = true;
    return g;
  }
  if (wait_until_ >= 0.0) {
    if (t < wait_until_) {
      g.standing = true;
      return g;
    }
    wait_until_ = -1.0;
    waited_ = true;
  }
  const int last = static_cast<int>(w.size()) - 1;
  // Advance past reached waypoints.
  while (true) {
    const int target = segment_ + 1;
    const Eigen::Vector2d a = At(w[segment_]);
    const Eigen::Vector2d b = At(w[target]);
    const bool is_stop = target == last || w[target].wait > 0.0;
    const double dist = (b - p).norm();
    const Eigen::Vector2d ab = b - a;
    const double len = ab.norm();
    const double s = len > 0.0 ? (p - a).dot(ab) / len : 0.0;
    if (is_stop) {
      if (dist > kStopTolerance && !(s >= len && dist < kPassTolerance &&
                                     std::abs(state.twist.v) < 1e-3)) {
        break;
      }
      if (target == last) {
        finished_ = true;
        g.standing = true;
        return g;
      }
      if (!waited_) {
        // The wait starts once the robot has braked to a standstill.
        if (std::abs(state.twist.v) < 1e-9) wait_until_ = t + w[target].wait;
        g.standing = true;
        return g;
      }
      waited_ = false;
      ++segment_;
    } else {
      if (dist > kPassTolerance && s < len) break;
      ++segment_;
    }
  }
  // Next stop and the projection on the current segment.
  int stop = segment_ + 1;
  while (stop < last && w[stop].wait <= 0.0) ++stop;
  const Eigen::Vector2d a = At(w[segment_]);
  const Eigen::Vector2d ab = At(w[segment_ + 1]) - a;
  const double len = ab.norm();
  const double s =
      len > 0.0 ? std::clamp((p - a).dot(ab) / len, 0.0, len) : 0.0;
  // Carrot: lookahead further along the path, not beyond the stop.
  double remaining = lookahead_;
  int i = segment_;
  double si = s;
  Eigen::Vector2d carrot = At(w[stop]);
  while (i < stop) {
    const Eigen::Vector2d wa = At(w[i]);
    const Eigen::Vector2d wb = At(w[i + 1]);
    const double li = (wb - wa).norm();
    if (si + remaining <= li) {
      carrot = wa + (wb - wa) * ((si + remaining) / std::max(li, 1e-12));
      break;
    }
    remaining -= li - si;
    si = 0.0;
    ++i;
  }
  // Near a stop, aim at the stop itself so that the robot ends on it.
  const double d_stop =
      std::max(DistanceAlong(segment_, s, stop), (At(w[stop]) - p).norm());
  if (d_stop < lookahead_) carrot = At(w[stop]);
  g.carrot = carrot;
  g.v_ref = std::min(spec_.speed,
                     std::sqrt(2.0 * spec_.max_accel *
                               std::max(0.0, d_stop - 0.5 * kStopTolerance)));
  return g;
}

Twist2 PathFollower::Track(const ObjectState& state,
                           const Guidance& guidance,
                           double dt) const {
  Twist2 cmd;
  const double dv_max = spec_.max_accel * dt;
  if (guidance.standing) {
    cmd.v = std::clamp(0.0, state.twist.v - dv_max, state.twist.v + dv_max);
    cmd.omega = 0.0;
    return cmd;
  }
  const Eigen::Vector2d d =
      guidance.carrot - Eigen::Vector2d(state.pose.x, state.pose.y);
  const double alpha =
      d.squaredNorm() > 1e-12
          ? WrapAngle(std::atan2(d.y(), d.x()) - state.pose.theta)
          : 0.0;
  cmd.omega =
      std::clamp(kHeadingGain * alpha, -spec_.max_yaw_rate, spec_.max_yaw_rate);
  const double v_ref = guidance.v_ref * std::max(0.0, std::cos(alpha));
  cmd.v = std::clamp(v_ref, state.twist.v - dv_max, state.twist.v + dv_max);
  return cmd;
}

}  // namespace sim
}  // namespace dynojepp

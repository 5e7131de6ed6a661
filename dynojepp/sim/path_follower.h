// Waypoint tracker of the simulated objects: a carrot (pure-pursuit style)
// follower with a trapezoidal speed profile.
//
// The path is the polyline through the waypoints. Each step the follower
// projects the robot onto its current segment, takes the carrot `lookahead`
// metres further along the path (not beyond the next stop), and
//  * steers:  omega = clamp(kHeadingGain * alpha, +-max_yaw_rate), alpha the
//             carrot's bearing in the body frame;
//  * speeds:  v_ref = min(speed, sqrt(2 max_accel d_stop)) * max(0, cos alpha),
//             d_stop the path distance to the next stop (a waypoint with a
//             wait, or the last one); v follows v_ref with |dv| <= max_accel
//             dt.
// A stop waypoint is reached within kStopTolerance; the robot brakes to a
// standstill there and then stands for its wait time. Before start_delay it
// stands at the first waypoint.
#ifndef DYNOJEPP_SIM_PATH_FOLLOWER_H_
#define DYNOJEPP_SIM_PATH_FOLLOWER_H_

#include "Eigen/Core"
#include "dynojepp/sim/diff_drive.h"
#include "dynojepp/sim/dynamic_object.h"

namespace dynojepp {
namespace sim {

class PathFollower {
 public:
  static constexpr double kHeadingGain = 2.0;     // 1/s
  static constexpr double kStopTolerance = 0.05;  // m
  static constexpr double kPassTolerance = 0.3;   // m, for pass-through points

  explicit PathFollower(const ObjectSpec& spec);

  // What the follower wants this step: the carrot point and the speed
  // profile's reference speed (before heading and acceleration limits).
  struct Guidance {
    Eigen::Vector2d carrot = Eigen::Vector2d::Zero();
    double v_ref = 0.0;
    bool standing = false;  // before the start, waiting, or finished
  };

  // Advances the follower's progress along the path for the robot at `state`
  // at time t (seconds since the start) and returns its guidance.
  Guidance Update(const ObjectState& state, double t);

  // The command that tracks `guidance` from `state` (see the file comment).
  Twist2 Track(const ObjectState& state,
               const Guidance& guidance,
               double dt) const;

  bool finished() const { return finished_; }
  int next_waypoint() const { return segment_ + 1; }

 private:
  // Path length from the point at parameter s on segment i to waypoint j.
  double DistanceAlong(int i, double s, int j) const;

  ObjectSpec spec_;
  double lookahead_;
  int segment_ = 0;           // heading from waypoint segment_ to segment_+1
  double wait_until_ = -1.0;  // standing until this time when >= 0
  bool waited_ = false;       // the wait at waypoint segment_+1 is done
  bool finished_ = false;
};

}  // namespace sim
}  // namespace dynojepp

#endif  // DYNOJEPP_SIM_PATH_FOLLOWER_H_

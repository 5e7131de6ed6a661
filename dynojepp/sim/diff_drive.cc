#include "dynojepp/sim/diff_drive.h"

#include <cmath>

#include "dynojepp/geometry/se2.h"

namespace dynojepp {
namespace sim {

PlanarPose IntegrateDiffDrive(const PlanarPose& pose,
                              const Twist2& twist,
                              double dt) {
  const double turn = twist.omega * dt;
  PlanarPose out;
  out.theta = WrapAngle(pose.theta + turn);
  if (std::abs(turn) < kStraightLineTurn) {
    // Chord of length v dt (1 - turn^2/24 ~ 1) along the midpoint heading.
    const double heading = pose.theta + 0.5 * turn;
    out.x = pose.x + twist.v * dt * std::cos(heading);
    out.y = pose.y + twist.v * dt * std::sin(heading);
    return out;
  }
  // Chord form of the arc: length 2 v/omega sin(turn/2) along the midpoint
  // heading; better conditioned than the difference of sines.
  const double chord = 2.0 * twist.v / twist.omega * std::sin(0.5 * turn);
  const double heading = pose.theta + 0.5 * turn;
  out.x = pose.x + chord * std::cos(heading);
  out.y = pose.y + chord * std::sin(heading);
  return out;
}

}  // namespace sim
}  // namespace dynojepp

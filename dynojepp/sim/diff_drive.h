// Differential-drive (unicycle) kinematics, integrated exactly.
//
// With a constant command (v, omega) held over dt the body moves on a circular
// arc:
//   theta' = theta + omega dt
//   x'     = x + v/omega (sin(theta') - sin(theta))
//   y'     = y - v/omega (cos(theta') - cos(theta))
// and on a straight line when omega ~ 0. The chord of that arc points along
// theta + omega dt / 2, so the planner's midpoint model (paper Eq. 8) has the
// exact heading and differs only in the chord length (v dt vs
// 2 v/omega sin(omega dt / 2)).
#ifndef DYNOJEPP_SIM_DIFF_DRIVE_H_
#define DYNOJEPP_SIM_DIFF_DRIVE_H_

namespace dynojepp {
namespace sim {

// Planar pose on the ground: position and heading of the body x axis.
struct PlanarPose {
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;
};

// Translational and angular velocity of a unicycle.
struct Twist2 {
  double v = 0.0;
  double omega = 0.0;
};

// |omega dt| below which the straight-line limit (with a second-order
// correction) replaces the arc formula, whose division would lose precision.
constexpr double kStraightLineTurn = 1e-9;

// The pose after holding `twist` for dt seconds (exact). The returned heading
// is wrapped to (-pi, pi].
PlanarPose IntegrateDiffDrive(const PlanarPose& pose,
                              const Twist2& twist,
                              double dt);

}  // namespace sim
}  // namespace dynojepp

#endif  // DYNOJEPP_SIM_DIFF_DRIVE_H_

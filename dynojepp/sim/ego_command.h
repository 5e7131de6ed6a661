// The command a controller gives the simulated ego robot for one step: a
// velocity (v, omega) held over dt, or an acceleration a = (a_v, a_omega)
// that the simulator turns into v_{k+1} = v_k + a dt (paper Sec. V-D: the
// executed command is a_k, equivalently v_{k+1}) and then holds v_{k+1} over
// dt. Either way the executed velocity is clamped to the ego's limits; a
// non-finite command is replaced by a full stop (counted as invalid).
#ifndef DYNOJEPP_SIM_EGO_COMMAND_H_
#define DYNOJEPP_SIM_EGO_COMMAND_H_

namespace dynojepp {
namespace sim {

struct EgoCommand {
  enum class Kind { kVelocity, kAcceleration };
  Kind kind = Kind::kVelocity;
  double linear = 0.0;   // v (m/s) or a_v (m/s^2)
  double angular = 0.0;  // omega (rad/s) or a_omega (rad/s^2)

  static EgoCommand Velocity(double v, double omega) {
    return {Kind::kVelocity, v, omega};
  }
  static EgoCommand Acceleration(double a_v, double a_omega) {
    return {Kind::kAcceleration, a_v, a_omega};
  }
};

}  // namespace sim
}  // namespace dynojepp

#endif  // DYNOJEPP_SIM_EGO_COMMAND_H_

// Proprioceptive and global pose measurements of the ego robot: noisy
// odometry every frame and a low-rate global pose ("GPS", paper Sec. VII-A),
// with the noise models of measurements.h.
#ifndef DYNOJEPP_SIM_POSE_SENSORS_H_
#define DYNOJEPP_SIM_POSE_SENSORS_H_

#include <random>

#include "dynojepp/sim/measurements.h"

namespace dynojepp {
namespace sim {

struct PoseSensorParams {
  double odometry_sigma_translation = 0.01;  // m per step, per axis
  double odometry_sigma_rotation = 0.005;    // rad per step, per axis
  double gps_rate = 1.0;                     // Hz; 0 disables it
  double gps_sigma_position = 0.1;           // m, per axis
  double gps_sigma_yaw = 0.02;               // rad
};

OdometryMeasurement MeasureOdometry(const SE3d& T_world_prev,
                                    const SE3d& T_world_curr,
                                    double sigma_translation,
                                    double sigma_rotation,
                                    std::mt19937* rng);

GlobalPoseMeasurement MeasureGlobalPose(const SE3d& T_world_body,
                                        double sigma_position,
                                        double sigma_yaw,
                                        std::mt19937* rng);

// Whether frame k (time k dt) carries a GPS measurement: every
// max(1, round(1 / (rate dt))) frames, starting at k = 0; never if rate <= 0.
bool HasGlobalPose(int k, double dt, double rate);

}  // namespace sim
}  // namespace dynojepp

#endif  // DYNOJEPP_SIM_POSE_SENSORS_H_

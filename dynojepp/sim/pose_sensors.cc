#include "dynojepp/sim/pose_sensors.h"

#include <algorithm>
#include <cmath>

#include "dynojepp/geometry/se2.h"

namespace dynojepp {
namespace sim {
namespace {

double Gaussian(double sigma, std::mt19937* rng) {
  if (sigma <= 0.0) return 0.0;
  std::normal_distribution<double> n(0.0, sigma);
  return n(*rng);
}

}  // namespace

OdometryMeasurement MeasureOdometry(const SE3d& T_world_prev,
                                    const SE3d& T_world_curr,
                                    double sigma_translation,
                                    double sigma_rotation,
                                    std::mt19937* rng) {
  Vector6d xi;
  for (int i = 0; i < 3; ++i) xi[i] = Gaussian(sigma_translation, rng);
  for (int i = 3; i < 6; ++i) xi[i] = Gaussian(sigma_rotation, rng);
  OdometryMeasurement m;
  m.T_prev_curr = T_world_prev.inverse() * T_world_curr * SE3d::Exp(xi);
  m.sigma_translation = sigma_translation;
  m.sigma_rotation = sigma_rotation;
  return m;
}

GlobalPoseMeasurement MeasureGlobalPose(const SE3d& T_world_body,
                                        double sigma_position,
                                        double sigma_yaw,
                                        std::mt19937* rng) {
  GlobalPoseMeasurement m;
  m.p_world = T_world_body.translation();
  for (int i = 0; i < 3; ++i) m.p_world[i] += Gaussian(sigma_position, rng);
  m.yaw = WrapAngle(YawOf(T_world_body.rotation()) + Gaussian(sigma_yaw, rng));
  m.sigma_position = sigma_position;
  m.sigma_yaw = sigma_yaw;
  return m;
}

bool HasGlobalPose(int k, double dt, double rate) {
  if (rate <= 0.0) return false;
  const long period =
      std::max(1L, static_cast<long>(std::lround(1.0 / (rate * dt))));
  return k % period == 0;
}

}  // namespace sim
}  // namespace dynojepp

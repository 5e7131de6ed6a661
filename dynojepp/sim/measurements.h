// What the simulator hands the controller each frame k, and the ground truth
// it records for the metrics.
//
// Track ids are unique across static landmarks and object points; an object
// point also carries its object id (known data association, DESIGN §6).
#ifndef DYNOJEPP_SIM_MEASUREMENTS_H_
#define DYNOJEPP_SIM_MEASUREMENTS_H_

#include <optional>
#include <vector>

#include "Eigen/Core"
#include "dynojepp/geometry/se3.h"
#include "dynojepp/sim/diff_drive.h"

namespace dynojepp {
namespace sim {

// A measured 3D point in the camera's optical frame.
struct StaticPointMeasurement {
  int track_id = 0;
  Eigen::Vector3d p_camera = Eigen::Vector3d::Zero();
};

struct ObjectPointMeasurement {
  int object_id = 0;
  int track_id = 0;
  Eigen::Vector3d p_camera = Eigen::Vector3d::Zero();
};

// Noisy relative body motion from frame k-1 to k:
//   T_prev_curr = (T_world_body_{k-1})^{-1} T_world_body_k * Exp(n),
//   n = [rho; phi] ~ N(0, diag(sigma_translation^2 I3, sigma_rotation^2 I3)).
struct OdometryMeasurement {
  SE3d T_prev_curr;
  double sigma_translation = 0.0;  // m, per step, per axis
  double sigma_rotation = 0.0;     // rad, per step, per axis
};

// Low-rate global pose ("GPS"): position with isotropic noise and the yaw of
// the body with noise (roll and pitch are not measured).
struct GlobalPoseMeasurement {
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  double yaw = 0.0;
  double sigma_position = 0.0;  // m, per axis
  double sigma_yaw = 0.0;       // rad
};

struct Frame {
  int k = 0;
  double time = 0.0;  // k * dt
  std::vector<StaticPointMeasurement> static_points;
  std::vector<ObjectPointMeasurement> object_points;
  std::optional<OdometryMeasurement> odometry;  // absent at k = 0
  std::optional<GlobalPoseMeasurement> global_pose;
  // The velocity the ego executed over the last step (known to the robot:
  // the commanded velocity after the simulator's limits), zero at k = 0.
  Twist2 executed_velocity;
  // Camera extrinsic, constant over a run.
  SE3d T_body_camera;
};

struct ObjectGroundTruth {
  int object_id = 0;
  SE3d T_world_object;  // body-to-world, object frame at its centre
  PlanarPose pose;
  Twist2 twist;
};

struct GroundTruthFrame {
  int k = 0;
  double time = 0.0;
  SE3d T_world_body;  // ego body-to-world (body on the floor, z = 0)
  PlanarPose ego_pose;
  Twist2 ego_twist;
  std::vector<ObjectGroundTruth> objects;
};

}  // namespace sim
}  // namespace dynojepp

#endif  // DYNOJEPP_SIM_MEASUREMENTS_H_

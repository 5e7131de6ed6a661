#include "dynojepp/eval/synthetic_scene.h"

#include <cmath>
#include <random>

namespace dynojepp {
namespace {

SE3d Twist(double vx, double vy, double wz, double dt) {
  Vector6d xi;
  xi << vx * dt, vy * dt, 0, 0, 0, wz * dt;
  return SE3d::Exp(xi);
}

bool Visible(const Eigen::Vector3d& p_camera) {
  constexpr double kHalfFovH = 87.0 / 2 * M_PI / 180;
  constexpr double kHalfFovV = 58.0 / 2 * M_PI / 180;
  const double z = p_camera.z();
  if (z < 0.3 || z > 10.0) return false;
  return std::abs(std::atan2(p_camera.x(), z)) < kHalfFovH &&
         std::abs(std::atan2(p_camera.y(), z)) < kHalfFovV;
}

}  // namespace

std::vector<SyntheticObject> DefaultSceneObjects() {
  SyntheticObject a, b;
  a.L0 = SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(4.0, 1.0, 0.0));
  a.vx = 1.0;
  b.L0 = SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(6.0, -1.8, 0.0));
  b.vx = 1.3;
  b.wz = 0.35;
  return {a, b};
}

std::vector<SyntheticObject> HeadOnSceneObjects() {
  std::vector<SyntheticObject> objects = DefaultSceneObjects();
  SyntheticObject c;
  c.L0 = SE3d(
      Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ())),
      Eigen::Vector3d(18.0, 2.5, 0.0));
  c.vx = 0.8;
  objects.push_back(c);
  return objects;
}

SyntheticScene MakeSyntheticScene(const SyntheticSceneOptions& o) {
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> n01_dist(0.0, 1.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  auto n01 = [&](std::mt19937& r) { return n01_dist(r); };
  const double noise_scale = o.add_noise ? 1.0 : 0.0;
  auto noise01 = [&](std::mt19937& r) { return noise_scale * n01_dist(r); };
  SyntheticScene scene;

  // Static corridor: two walls of points either side of the path, and clutter.
  std::vector<Eigen::Vector3d> statics;
  for (int i = 0; i < o.static_points; ++i) {
    const double x = -2.0 + 30.0 * u01(rng);
    const double side = u01(rng) < 0.5 ? -1.0 : 1.0;
    const double y =
        side * (3.5 + 4.0 * u01(rng)) + 0.15 * x;  // follows the arc
    const double z = -1.0 + 3.0 * u01(rng);
    statics.emplace_back(x, y, z);
  }
  // Object points on a sphere of radius 0.5 around each centre.
  const size_t num_objects = o.objects.size();
  std::vector<std::vector<Eigen::Vector3d>> object_points(num_objects);
  for (auto& pts : object_points) {
    for (int n = 0; n < o.points_per_object; ++n) {
      Eigen::Vector3d d(n01(rng), n01(rng), n01(rng));
      pts.push_back(0.5 * d.normalized());
    }
  }
  // Motions per frame (constant body-frame twists).
  const SE3d robot_step = Twist(1.0, 0.0, 0.03, o.dt);
  std::vector<SE3d> object_step, L;
  for (const SyntheticObject& ob : o.objects) {
    object_step.push_back(Twist(ob.vx, ob.vy, ob.wz, o.dt));
    L.push_back(ob.L0);
  }
  SE3d X;

  for (int k = 0; k < o.frames; ++k) {
    if (k > 0) {
      X = X * robot_step;
      for (size_t j = 0; j < num_objects; ++j) L[j] = L[j] * object_step[j];
    }
    scene.gt_poses[k] = X;
    for (size_t j = 0; j < num_objects; ++j)
      scene.gt_object_poses[static_cast<int64_t>(j)][k] = L[j];

    FrameInput in;
    in.frame = k;
    if (k > 0) {
      Vector6d noise;
      for (int i = 0; i < 3; ++i) noise[i] = o.odometry_sigma_t * noise01(rng);
      for (int i = 3; i < 6; ++i) noise[i] = o.odometry_sigma_r * noise01(rng);
      OdometryMeasurement odo;
      odo.T_prev_curr = robot_step * SE3d::Exp(noise);
      odo.covariance.setZero();
      odo.covariance.diagonal()
          << Eigen::Vector3d::Constant(o.odometry_sigma_t * o.odometry_sigma_t),
          Eigen::Vector3d::Constant(o.odometry_sigma_r * o.odometry_sigma_r);
      in.odometry = odo;
    }
    if (o.global_pose_every > 0 && k % o.global_pose_every == 0) {
      GlobalPoseMeasurement g;
      g.p_world = X.translation() +
                  o.global_pose_sigma *
                      Eigen::Vector3d(noise01(rng), noise01(rng), noise01(rng));
      g.position_covariance = o.global_pose_sigma * o.global_pose_sigma *
                              Eigen::Matrix3d::Identity();
      in.global_pose = g;
    }
    const SE3d T_camera_world = (X * o.T_body_camera).inverse();
    auto observe =
        [&](int64_t track, int64_t object, const Eigen::Vector3d& p_world) {
          const Eigen::Vector3d p_c = T_camera_world * p_world;
          if (!Visible(p_c)) return;
          PointObservation obs;
          obs.track_id = track;
          obs.object_id = object;
          obs.p_camera = p_c + o.point_sigma * Eigen::Vector3d(noise01(rng),
                                                               noise01(rng),
                                                               noise01(rng));
          obs.covariance =
              o.point_sigma * o.point_sigma * Eigen::Matrix3d::Identity();
          in.points.push_back(obs);
        };
    for (size_t i = 0; i < statics.size(); ++i)
      observe(static_cast<int64_t>(i), kStaticObject, statics[i]);
    for (size_t j = 0; j < num_objects; ++j) {
      for (size_t n = 0; n < object_points[j].size(); ++n) {
        observe(
            1000000 + 10000 * static_cast<int64_t>(j) + static_cast<int64_t>(n),
            static_cast<int64_t>(j),
            L[j] * object_points[j][n]);
      }
    }
    scene.frames.push_back(std::move(in));
  }
  return scene;
}

}  // namespace dynojepp

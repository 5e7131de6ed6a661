// A synthetic Dynamic SLAM sequence for tests and benchmarks: a robot
// driving a gentle arc through a corridor of static points, seen by the
// default RGB-D camera (87 x 58 deg field of view, 0.3-10 m), with two
// spherical objects (radius 0.5 m, points on the surface): object 0 moves at
// constant velocity, object 1 drives a circle (constant body-frame twist), so
// it leaves and re-enters the view. Point measurements are in the camera
// frame with isotropic Gaussian noise; odometry is the true body motion
// perturbed on the right; every `global_pose_every` frames a noisy position
// fix is given. Fully determined by the seed.
//
// The objects are configurable (SyntheticObject: start pose and constant
// body-frame twist); the default is the two above. HeadOnSceneObjects() adds
// a third that drives towards the robot and passes it.
#ifndef DYNOJEPP_EVAL_SYNTHETIC_SCENE_H_
#define DYNOJEPP_EVAL_SYNTHETIC_SCENE_H_

#include <cstdint>
#include <map>
#include <vector>

#include "dynojepp/estimation/estimator.h"
#include "dynojepp/geometry/se3.h"

namespace dynojepp {

// A spherical object (radius 0.5 m, points on its surface) starting at L_0
// and moving with a constant body-frame twist (vx, vy forward/left, wz yaw
// rate; m/s, rad/s), i.e. L_k = L_{k-1} Exp([vx, vy, 0, 0, 0, wz] dt).
struct SyntheticObject {
  SE3d L0;
  double vx = 0.0;
  double vy = 0.0;
  double wz = 0.0;
};

// The default two objects: 0 constant-velocity ahead of the robot, 1 turning
// on a circle (it leaves and re-enters the view).
std::vector<SyntheticObject> DefaultSceneObjects();
// The default two plus object 2, driving head-on towards the robot at
// 0.8 m/s on a line 1 m to the left of the robot's path: first measured at
// frame ~44 (10 m), passes the robot at frame ~100.
std::vector<SyntheticObject> HeadOnSceneObjects();

struct SyntheticSceneOptions {
  int frames = 100;
  double dt = 0.1;  // s
  int static_points = 300;
  int points_per_object = 30;
  double point_sigma = 0.05;        // m, each camera axis
  double odometry_sigma_t = 0.01;   // m per frame
  double odometry_sigma_r = 0.002;  // rad per frame
  int global_pose_every = 0;        // 0: no global poses
  double global_pose_sigma = 0.3;   // m
  uint32_t seed = 1;
  // false: exact measurements, still reported with the sigmas above.
  bool add_noise = true;
  SE3d T_body_camera = DefaultTBodyCamera();
  std::vector<SyntheticObject> objects = DefaultSceneObjects();
};

struct SyntheticScene {
  std::vector<FrameInput> frames;    // frame indices 0 .. frames-1
  std::map<int64_t, SE3d> gt_poses;  // X_k = T_world_body
  // object -> frame -> L_k (object centre, every frame, seen or not).
  std::map<int64_t, std::map<int64_t, SE3d>> gt_object_poses;
};

SyntheticScene MakeSyntheticScene(const SyntheticSceneOptions& options);

}  // namespace dynojepp

#endif  // DYNOJEPP_EVAL_SYNTHETIC_SCENE_H_

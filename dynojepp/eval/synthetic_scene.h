// A synthetic Dynamic SLAM sequence for tests and benchmarks: a robot
// driving a gentle arc through a corridor of static points, seen by the
// default RGB-D camera (87 x 58 deg field of view, 0.3-10 m), with two
// spherical objects (radius 0.5 m, points on the surface): object 0 moves at
// constant velocity, object 1 drives a circle (constant body-frame twist), so
// it leaves and re-enters the view. Point measurements are in the camera
// frame with isotropic Gaussian noise; odometry is the true body motion
// perturbed on the right; every `global_pose_every` frames a noisy position
// fix is given. Fully determined by the seed.
#ifndef DYNOJEPP_EVAL_SYNTHETIC_SCENE_H_
#define DYNOJEPP_EVAL_SYNTHETIC_SCENE_H_

#include <cstdint>
#include <map>
#include <vector>

#include "dynojepp/estimation/estimator.h"
#include "dynojepp/geometry/se3.h"

namespace dynojepp {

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

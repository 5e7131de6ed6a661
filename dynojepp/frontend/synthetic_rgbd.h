// A small deterministic ray-casting renderer for RGB-D + instance-mask
// sequences, so that the frontend and the dataset loader can be tested
// without the (non-downloadable) KITTI / OMD sequences.
//
// The scene: the inside of an axis-aligned room (world z up, floor at
// z = room_min.z) whose walls, floor and ceiling carry a procedural
// high-contrast texture, and a few textured boxes moving on the floor. The
// robot (body x forward, z up) and every box follow unicycle trajectories
// (constant forward speed and yaw rate, integrated in closed form), so all
// poses are known exactly. The camera is mounted on the body with the RGB-D
// optical convention (z forward = body x, x right = -body y, y down =
// -body z) at camera_height above the floor; because neither camera nor
// boxes pitch or roll, every box rotation seen from the camera is a rotation
// about the camera y axis, which the KITTI object_pose.txt format requires.
//
// Texture: cells of texture_cell_m with a random grey level each (hash of the
// seed, surface and cell, so the texture is a pure function of surface
// coordinates and moves with its box), blended across a narrow band at the
// cell edges so that it is band-limited; colour tints per surface. No
// lighting, so brightness constancy holds exactly. Colour is the mean of
// supersampling^2 sub-pixel rays; depth (z along the optical axis) and the
// label come from the ray through the pixel centre (OpenCV convention:
// pixel (c, r) is centred at u = c, v = r), so they are exact.
#ifndef DYNOJEPP_FRONTEND_SYNTHETIC_RGBD_H_
#define DYNOJEPP_FRONTEND_SYNTHETIC_RGBD_H_

#include <cstdint>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "dynojepp/frontend/pinhole_camera.h"
#include "dynojepp/geometry/se3.h"
#include "opencv2/core.hpp"

namespace dynojepp {

// Planar constant-twist motion: at time t the body is at
// (x, y) = start + integral of speed * (cos yaw, sin yaw), yaw = start_yaw +
// yaw_rate * t.
struct UnicycleTrajectory {
  Eigen::Vector2d start = Eigen::Vector2d::Zero();
  double start_yaw = 0.0;
  double speed = 0.0;                              // m/s along the body x axis
  double yaw_rate = 0.0;                           // rad/s
  Eigen::Vector3d PositionAndYaw(double t) const;  // (x, y, yaw)
};

struct SyntheticBox {
  int object_id = 1;  // mask label, > 0
  Eigen::Vector3d half_extents = Eigen::Vector3d(0.4, 0.3, 0.4);
  UnicycleTrajectory trajectory;  // of the box centre, on the floor
  std::uint32_t texture_seed = 1;
};

struct SyntheticRgbdSettings {
  int width = 320;
  int height = 240;
  double fx = 250.0;
  double fy = 250.0;
  double cx = 159.5;
  double cy = 119.5;
  int supersampling = 2;  // sub-pixel rays per axis for colour
  int num_frames = 30;
  double frame_dt = 0.1;  // s
  Eigen::Vector3d room_min = Eigen::Vector3d(-5.0, -4.0, 0.0);
  Eigen::Vector3d room_max = Eigen::Vector3d(5.0, 4.0, 3.0);
  double texture_cell_m = 0.2;
  std::uint32_t seed = 7;
  double camera_height = 1.0;
  UnicycleTrajectory camera;
  std::vector<SyntheticBox> boxes;

  // The reference scene: 320x240, 30 frames at 10 Hz; the camera drives
  // forward at 0.4 m/s while turning slowly; two boxes cross the view, one
  // turning.
  static SyntheticRgbdSettings Default();
};

struct SyntheticObjectState {
  int object_id = 0;
  // Box centre frame (x forward, y left, z up).
  SE3d T_world_box;
  // The KITTI-convention object frame (see io/vdo_dataset.h): origin at the
  // bottom centre of the box, axes rotated like the camera optical frame is
  // on the body, so that T_camera_object = [Ry(r1 + pi/2) | t].
  SE3d T_world_object;
  int visible_pixels = 0;
  cv::Rect bbox;  // of the visible pixels; empty if not visible
};

struct SyntheticFrame {
  int index = 0;
  double timestamp = 0.0;
  cv::Mat bgr;      // CV_8UC3
  cv::Mat depth_m;  // CV_32FC1, z along the optical axis
  cv::Mat labels;   // CV_32SC1, 0 = room, else object_id
  SE3d T_world_camera;
  std::vector<SyntheticObjectState> objects;
};

class SyntheticRgbdScene {
 public:
  // Throws std::invalid_argument on inconsistent settings (sizes, ids, a box
  // or the camera outside the room).
  explicit SyntheticRgbdScene(const SyntheticRgbdSettings& settings);

  const SyntheticRgbdSettings& settings() const { return settings_; }
  PinholeCamera camera(double depth_scale = 1000.0) const;

  SE3d CameraPose(double t) const;           // T_world_camera
  SE3d BoxPose(int box, double t) const;     // T_world_box
  SE3d ObjectPose(int box, double t) const;  // T_world_object (KITTI frame)

  SyntheticFrame Render(int frame) const;

 private:
  SyntheticRgbdSettings settings_;
};

// The camera-mount rotation R_body_camera (optical convention).
Eigen::Matrix3d BodyFromOpticalRotation();

// Renders every frame and writes them in the VDO-SLAM layout (see
// io/vdo_dataset.h) into root, with 16-bit depth in millimetres
// (DepthMapFactor 1000) or, if disparity is set, KITTI-style disparity * 256
// with bf = 0.5 m * fx. Returns the number of frames.
int WriteSyntheticVdoSequence(const SyntheticRgbdScene& scene,
                              const std::string& root,
                              bool text_masks = true,
                              bool disparity = false);

}  // namespace dynojepp

#endif  // DYNOJEPP_FRONTEND_SYNTHETIC_RGBD_H_

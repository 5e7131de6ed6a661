#include "dynojepp/frontend/synthetic_rgbd.h"

#include <cmath>
#include <stdexcept>

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

TEST(SyntheticRgbdTest, RenderingIsDeterministic) {
  const SyntheticRgbdScene scene(SyntheticRgbdSettings::Default());
  const SyntheticFrame a = scene.Render(7);
  const SyntheticFrame b = scene.Render(7);
  EXPECT_EQ(cv::norm(a.bgr, b.bgr, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.depth_m, b.depth_m, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.labels, b.labels, cv::NORM_INF), 0.0);
  SyntheticRgbdSettings other = SyntheticRgbdSettings::Default();
  other.seed = 8;
  const SyntheticFrame c = SyntheticRgbdScene(other).Render(7);
  EXPECT_GT(cv::norm(a.bgr, c.bgr, cv::NORM_L1), 1e5) << "seed has no effect";
}

TEST(SyntheticRgbdTest, DepthAndLabelsMatchAnIndependentRayCast) {
  // Check pixel centres against an independent computation: the ray through
  // pixel (c, r) hits the floor plane at z = 0 (rows below the horizon, in
  // the middle columns and away from the boxes).
  const SyntheticRgbdSettings s = SyntheticRgbdSettings::Default();
  const SyntheticRgbdScene scene(s);
  const SyntheticFrame f = scene.Render(0);
  const Eigen::Matrix3d R = f.T_world_camera.rotation().toRotationMatrix();
  const Eigen::Vector3d o = f.T_world_camera.translation();
  int checked = 0;
  for (int r = 200; r < s.height; r += 5) {
    for (int c = 150; c < 200; c += 7) {
      const Eigen::Vector3d d =
          R * Eigen::Vector3d((c - s.cx) / s.fx, (r - s.cy) / s.fy, 1.0);
      const double z = -o.z() / d.z();  // the floor
      const Eigen::Vector3d p = o + z * d;
      if (f.labels.at<int>(r, c) != 0) continue;
      ASSERT_GT(p.x(), s.room_min.x());
      EXPECT_NEAR(f.depth_m.at<float>(r, c), z, 1e-5 * z);
      ++checked;
    }
  }
  EXPECT_GT(checked, 50);
  // The boxes are labelled where their centres project.
  for (const SyntheticObjectState& o : f.objects) {
    const Eigen::Vector3d p_c =
        f.T_world_camera.inverse() * o.T_world_box.translation();
    const Eigen::Vector2d px = scene.camera().Project(p_c);
    EXPECT_EQ(f.labels.at<int>(cvRound(px.y()), cvRound(px.x())), o.object_id);
    EXPECT_GT(o.visible_pixels, 1000);
    EXPECT_TRUE(o.bbox.contains(cv::Point(cvRound(px.x()), cvRound(px.y()))));
  }
}

TEST(SyntheticRgbdTest, ObjectFrameIsRigidOnTheBoxAndYawOnlyInTheCamera) {
  const SyntheticRgbdScene scene(SyntheticRgbdSettings::Default());
  for (double t : {0.0, 1.3, 2.9}) {
    for (int b = 0; b < 2; ++b) {
      const SE3d T_box_object =
          scene.BoxPose(b, t).inverse() * scene.ObjectPose(b, t);
      const SE3d T_box_object_0 =
          scene.BoxPose(b, 0.0).inverse() * scene.ObjectPose(b, 0.0);
      EXPECT_LT(
          (T_box_object.translation() - T_box_object_0.translation()).norm(),
          1e-12);
      EXPECT_LT(
          T_box_object.rotation().angularDistance(T_box_object_0.rotation()),
          1e-12);
      const Eigen::Matrix3d R_camera_object =
          (scene.CameraPose(t).inverse() * scene.ObjectPose(b, t))
              .rotation()
              .toRotationMatrix();
      // A rotation about the camera y axis.
      EXPECT_NEAR(R_camera_object(1, 1), 1.0, 1e-12);
    }
  }
}

TEST(SyntheticRgbdTest, UnicycleTrajectoryIntegratesTheTwist) {
  UnicycleTrajectory u;
  u.start = Eigen::Vector2d(1.0, -2.0);
  u.start_yaw = 0.3;
  u.speed = 0.7;
  u.yaw_rate = -0.4;
  // Brute-force integration.
  Eigen::Vector2d p = u.start;
  const int n = 200000;
  const double t_end = 2.5;
  for (int i = 0; i < n; ++i) {
    const double t = (i + 0.5) * t_end / n;
    const double yaw = u.start_yaw + u.yaw_rate * t;
    p += u.speed * t_end / n * Eigen::Vector2d(std::cos(yaw), std::sin(yaw));
  }
  const Eigen::Vector3d q = u.PositionAndYaw(t_end);
  EXPECT_LT((q.head<2>() - p).norm(), 1e-8);
  EXPECT_NEAR(q.z(), 0.3 - 0.4 * 2.5, 1e-15);
}

TEST(SyntheticRgbdTest, RejectsInconsistentSettings) {
  SyntheticRgbdSettings s = SyntheticRgbdSettings::Default();
  s.boxes[1].object_id = s.boxes[0].object_id;
  EXPECT_THROW(SyntheticRgbdScene{s}, std::invalid_argument);
  s = SyntheticRgbdSettings::Default();
  s.camera.speed = 10.0;  // drives through the wall
  EXPECT_THROW(SyntheticRgbdScene{s}, std::invalid_argument);
  s = SyntheticRgbdSettings::Default();
  const SyntheticRgbdScene scene(s);
  EXPECT_THROW(scene.Render(s.num_frames), std::out_of_range);
}

}  // namespace
}  // namespace dynojepp

#include "dynojepp/frontend/track_consistency.h"

#include "gtest/gtest.h"

namespace dynojepp {
namespace {

TEST(TrackConsistencyTest, MeasuresDriftInTheAttachedFrame) {
  const SE3d T_world_camera_0;
  const SE3d T_world_camera_1(
      Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY())),
      Eigen::Vector3d(0.5, 0.0, 0.1));
  const SE3d T_world_object_0(Eigen::Quaterniond::Identity(),
                              Eigen::Vector3d(0, 0, 4));
  const SE3d T_world_object_1(
      Eigen::Quaterniond(Eigen::AngleAxisd(-0.3, Eigen::Vector3d::UnitY())),
      Eigen::Vector3d(1, 0, 4));
  const Eigen::Vector3d m_world(1, 2, 5);
  const Eigen::Vector3d m_object(0.1, -0.2, 0.3);

  auto obs = [](std::int64_t id, int object, const Eigen::Vector3d& p) {
    FrontendObservation o;
    o.track_id = id;
    o.object_id = object;
    o.p_camera = p;
    return o;
  };
  TrackConsistency c;
  c.AddFrame(
      {obs(1, 0, T_world_camera_0.inverse() * m_world),
       obs(2, 3, T_world_camera_0.inverse() * (T_world_object_0 * m_object))},
      T_world_camera_0,
      {{3, T_world_object_0}});
  // Frame 1: the static point is 1 cm off, the object point exact.
  c.AddFrame(
      {obs(1,
           0,
           T_world_camera_1.inverse() *
               (m_world + Eigen::Vector3d(0.01, 0, 0))),
       obs(2, 3, T_world_camera_1.inverse() * (T_world_object_1 * m_object))},
      T_world_camera_1,
      {{3, T_world_object_1}});
  ASSERT_EQ(c.static_errors().size(), 1u);
  ASSERT_EQ(c.object_errors().size(), 1u);
  EXPECT_NEAR(c.static_errors()[0], 0.01, 1e-12);
  EXPECT_NEAR(c.object_errors()[0], 0.0, 1e-12);
  EXPECT_EQ(c.StaticStats().tracks, 1);
  EXPECT_EQ(c.ObjectStats().tracks, 1);
  EXPECT_NEAR(c.StaticStats().max_m, 0.01, 1e-12);
  // An object without a pose is skipped.
  c.AddFrame({obs(2, 3, Eigen::Vector3d(0, 0, 1))}, T_world_camera_1, {});
  EXPECT_EQ(c.object_errors().size(), 1u);
}

}  // namespace
}  // namespace dynojepp

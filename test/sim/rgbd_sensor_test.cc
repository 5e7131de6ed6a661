#include "dynojepp/sim/rgbd_sensor.h"

#include <cmath>
#include <cstdio>
#include <random>

#include "dynojepp/geometry/se2.h"
#include "dynojepp/sim/collision.h"
#include "dynojepp/sim/dynamic_object.h"
#include "dynojepp/map/map_io.h"
#include "gtest/gtest.h"
#include "test/sim/test_grids.h"

namespace dynojepp {
namespace sim {
namespace {

// An independent camera model: the optical axes written out in the world for
// a level camera at height h, forward offset f on a robot at (x, y, theta).
struct PlainCamera {
  Eigen::Vector3d c, ax, ay, az;
  PlainCamera(const PlanarPose& p, double f, double h) {
    const double ct = std::cos(p.theta);
    const double st = std::sin(p.theta);
    c = Eigen::Vector3d(p.x + f * ct, p.y + f * st, h);
    az = Eigen::Vector3d(ct, st, 0);   // forward
    ax = Eigen::Vector3d(st, -ct, 0);  // right
    ay = Eigen::Vector3d(0, 0, -1);    // down
  }
  Eigen::Vector3d ToCamera(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d d = p - c;
    return Eigen::Vector3d(ax.dot(d), ay.dot(d), az.dot(d));
  }
};

struct Cylinder {
  Eigen::Vector2d centre;
  double radius, z0, z1;
};

// Brute-force march from the camera towards p, sampling every `step` metres
// up to `margin` before p; blocked if a sample is in an occupied cell or in
// a cylinder.
bool MarchBlocked(const OccupancyGrid& g,
                  const std::vector<Cylinder>& cyl,
                  const Eigen::Vector3d& c,
                  const Eigen::Vector3d& p,
                  double step,
                  double margin) {
  const Eigen::Vector3d d = p - c;
  const double L = d.norm();
  for (double s = 0.0; s <= L - margin; s += step) {
    const Eigen::Vector3d q = c + d * (s / L);
    if (g.IsOccupiedAt(q.x(), q.y())) return true;
    for (const Cylinder& k : cyl) {
      if ((q.head<2>() - k.centre).norm() < k.radius && q.z() > k.z0 &&
          q.z() < k.z1) {
        return true;
      }
    }
  }
  return false;
}

class RgbdSensorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    grid_ = LoadOccupancyGrid(testing::WarehouseYaml());
    landmarks_ = GenerateStaticLandmarks(grid_, StaticLandmarkOptions());
    for (int j = 0; j < 2; ++j) {
      ObjectSpec spec;
      spec.id = j + 1;
      spec.radius = 0.3 + 0.1 * j;
      spec.height = 0.6 + 0.4 * j;
      specs_.push_back(spec);
    }
    for (const ObjectSpec& s : specs_) points_.push_back(ObjectBodyPoints(s));
  }

  std::vector<SensedObject> Objects(const std::vector<PlanarPose>& poses) {
    std::vector<SensedObject> out;
    int next_id = 100000;
    for (size_t j = 0; j < specs_.size(); ++j) {
      SensedObject o;
      o.object_id = specs_[j].id;
      o.T_world_object = ObjectPose(specs_[j], poses[j]);
      o.radius = specs_[j].radius;
      o.height = specs_[j].height;
      o.points_object = &points_[j];
      o.first_track_id = next_id;
      next_id += static_cast<int>(points_[j].size());
      out.push_back(o);
    }
    return out;
  }

  OccupancyGrid grid_;
  std::vector<StaticLandmark> landmarks_;
  std::vector<ObjectSpec> specs_;
  std::vector<std::vector<Eigen::Vector3d>> points_;
};

TEST_F(RgbdSensorTest, VisibilityMatchesBruteForceMarch) {
  CameraModel camera;  // defaults: 87 x 58 deg, 0.3 - 10 m, at (0.1, 0, 0.5)
  const RgbdSensor sensor(camera, &grid_, landmarks_);
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> ux(0.6, 23.4);
  std::uniform_real_distribution<double> uy(0.6, 15.4);
  std::uniform_real_distribution<double> ut(-M_PI, M_PI);
  const double tan_h = std::tan(0.5 * camera.horizontal_fov);
  const double tan_v = std::tan(0.5 * camera.vertical_fov);
  int poses = 0;
  int visible = 0;
  int blocked_by_map_or_object = 0;
  int grazing = 0;
  while (poses < 12) {
    PlanarPose ego{ux(rng), uy(rng), ut(rng)};
    if (DiscHitsOccupied(grid_, ego.x, ego.y, 0.3)) continue;
    // Two objects 1.5 - 3 m in front of the ego, in free space.
    std::vector<PlanarPose> obj;
    for (int j = 0; j < 2; ++j) {
      const double d = 1.5 + 1.5 * j;
      const double a = ego.theta + (j == 0 ? 0.2 : -0.3);
      obj.push_back(
          {ego.x + d * std::cos(a), ego.y + d * std::sin(a), ut(rng)});
    }
    bool free = true;
    for (int j = 0; j < 2; ++j) {
      free = free &&
             !DiscHitsOccupied(grid_, obj[j].x, obj[j].y, specs_[j].radius);
    }
    if (!free) continue;
    ++poses;
    const std::vector<SensedObject> objects = Objects(obj);
    std::vector<Cylinder> cyl;
    for (const SensedObject& o : objects) {
      const Eigen::Vector3d& t = o.T_world_object.translation();
      cyl.push_back({t.head<2>(),
                     o.radius,
                     t.z() - 0.5 * o.height,
                     t.z() + 0.5 * o.height});
    }
    const PlainCamera plain(ego, 0.1, 0.5);
    const SE3d T_world_camera =
        FromPlanar(ego.x, ego.y, ego.theta) * camera.T_body_camera;
    std::vector<Eigen::Vector3d> candidates;
    for (const StaticLandmark& lm : landmarks_)
      candidates.push_back(lm.p_world);
    for (const SensedObject& o : objects) {
      for (const Eigen::Vector3d& m : *o.points_object) {
        candidates.push_back(o.T_world_object * m);
      }
    }
    for (const Eigen::Vector3d& p : candidates) {
      const Eigen::Vector3d q = plain.ToCamera(p);
      const bool in_fov = q.z() >= 0.3 && q.z() <= 10.0 &&
                          std::abs(q.x()) <= tan_h * q.z() &&
                          std::abs(q.y()) <= tan_v * q.z();
      const bool seen = sensor.IsVisible(T_world_camera, p, objects);
      if (!in_fov) {
        EXPECT_FALSE(seen) << p.transpose();
        continue;
      }
      // Lenient march (stops 2 cm short) and strict march (1 mm short).
      const bool lenient = MarchBlocked(grid_, cyl, plain.c, p, 0.002, 0.02);
      const bool strict = MarchBlocked(grid_, cyl, plain.c, p, 0.0005, 0.001);
      if (seen) {
        EXPECT_FALSE(lenient) << "seen through an obstacle: " << p.transpose();
        ++visible;
      } else {
        if (strict) {
          ++blocked_by_map_or_object;
        } else {
          ++grazing;  // hidden by less than the march step
        }
      }
      if (strict) {
        EXPECT_FALSE(seen) << "missed an occluder: " << p.transpose();
      }
    }
  }
  RecordProperty("visible", visible);
  RecordProperty("occluded", blocked_by_map_or_object);
  RecordProperty("grazing", grazing);
  std::printf("visible %d occluded %d grazing %d\n",
              visible,
              blocked_by_map_or_object,
              grazing);
  EXPECT_GT(visible, 500);
  EXPECT_GT(blocked_by_map_or_object, 500);
  // Hidden-but-the-march-disagrees cases are slivers: rare.
  EXPECT_LT(grazing, 0.01 * (visible + blocked_by_map_or_object));
}

TEST_F(RgbdSensorTest, BackFacesAndPointsBehindWallsAreNeverMeasured) {
  CameraModel camera;
  camera.depth_sigma = 0.0;
  const RgbdSensor sensor(camera, &grid_, landmarks_);
  // Looking east along aisle A1 from its west end.
  const PlanarPose ego{2.8, 7.1, 0.0};
  Frame frame;
  std::mt19937 rng(1);
  sensor.Measure(FromPlanar(ego.x, ego.y, ego.theta), {}, &rng, &frame);
  ASSERT_GT(frame.static_points.size(), 50u);
  const Eigen::Vector3d c =
      FromPlanar(ego.x, ego.y, ego.theta) * camera.T_body_camera.translation();
  for (const StaticPointMeasurement& m : frame.static_points) {
    const StaticLandmark& lm = landmarks_[m.track_id];
    EXPECT_LT(lm.normal_world.dot(lm.p_world - c), 0.0)
        << "a back face was measured: " << lm.p_world.transpose();
    // Aisles A2 and A3 are hidden by shelf R2 except through the cross aisle.
    if (lm.p_world.x() < 10.8 || lm.p_world.x() > 13.2) {
      EXPECT_LE(lm.p_world.y(), 8.2 + 1e-9) << lm.p_world.transpose();
    }
    EXPECT_GE(lm.p_world.y(), 6.0 - 1e-9) << lm.p_world.transpose();
  }
}

TEST_F(RgbdSensorTest, ObjectsOccludeAndSelfOcclude) {
  CameraModel camera;
  camera.depth_sigma = 0.0;
  const RgbdSensor sensor(camera, &grid_, landmarks_);
  const PlanarPose ego{2.8, 7.1, 0.0};
  Frame free_frame;
  std::mt19937 rng(1);
  sensor.Measure(FromPlanar(ego.x, ego.y, ego.theta), {}, &rng, &free_frame);
  // One object 2 m ahead, the other parked far away.
  const std::vector<SensedObject> objects =
      Objects({{4.8, 7.1, 0.0}, {20.0, 10.3, 0.0}});
  Frame frame;
  sensor.Measure(FromPlanar(ego.x, ego.y, ego.theta), objects, &rng, &frame);
  EXPECT_LT(frame.static_points.size(), free_frame.static_points.size());
  int near_points = 0;
  for (const ObjectPointMeasurement& m : frame.object_points) {
    EXPECT_EQ(m.object_id, 1);  // object 2 is behind shelf R2
    const Eigen::Vector3d& m_obj =
        points_[0][m.track_id - objects[0].first_track_id];
    // Only the half facing the camera (x_object < 0 faces the ego).
    EXPECT_LT(m_obj.x(), 0.0);
    ++near_points;
  }
  EXPECT_GT(near_points, 6);
}

TEST_F(RgbdSensorTest, DepthNoiseIsGaussianAlongTheRay) {
  std::mt19937 rng(5);
  const Eigen::Vector3d p(0.7, -0.4, 4.0);
  const int n = 20000;
  double sum = 0.0;
  double sum_sq = 0.0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d z = AddDepthNoise(p, 0.1, &rng);
    EXPECT_LT(z.cross(p).norm(), 1e-12 * p.squaredNorm());  // along the ray
    const double e = z.z() - p.z();
    sum += e;
    sum_sq += e * e;
  }
  const double mean = sum / n;
  const double sigma = std::sqrt(sum_sq / n - mean * mean);
  // 4 standard errors: mean 4 * 0.1 / sqrt(n) = 0.0028; sigma ~ 2.0 %.
  EXPECT_NEAR(mean, 0.0, 0.0028);
  EXPECT_NEAR(sigma, 0.1, 0.002);
  // sigma = 0 is noise free.
  EXPECT_EQ(AddDepthNoise(p, 0.0, &rng), p);
}

TEST(CameraModelTest, FrustumLimits) {
  CameraModel c;
  const double th = std::tan(0.5 * c.horizontal_fov);
  const double tv = std::tan(0.5 * c.vertical_fov);
  EXPECT_TRUE(c.InFrustum(Eigen::Vector3d(0, 0, 5)));
  EXPECT_TRUE(c.InFrustum(Eigen::Vector3d(0.999 * th * 5, 0, 5)));
  EXPECT_FALSE(c.InFrustum(Eigen::Vector3d(1.001 * th * 5, 0, 5)));
  EXPECT_TRUE(c.InFrustum(Eigen::Vector3d(0, -0.999 * tv * 5, 5)));
  EXPECT_FALSE(c.InFrustum(Eigen::Vector3d(0, 1.001 * tv * 5, 5)));
  EXPECT_FALSE(c.InFrustum(Eigen::Vector3d(0, 0, 0.29)));
  EXPECT_FALSE(c.InFrustum(Eigen::Vector3d(0, 0, 10.01)));
  EXPECT_FALSE(c.InFrustum(Eigen::Vector3d(0, 0, -5)));
  // The default mount looks along body x with image x to the right (-y).
  const SE3d& T = c.T_body_camera;
  EXPECT_TRUE((T.rotation() * Eigen::Vector3d::UnitZ())
                  .isApprox(Eigen::Vector3d::UnitX(), 1e-12));
  EXPECT_TRUE((T.rotation() * Eigen::Vector3d::UnitX())
                  .isApprox(-Eigen::Vector3d::UnitY(), 1e-12));
  EXPECT_TRUE((T.rotation() * Eigen::Vector3d::UnitY())
                  .isApprox(-Eigen::Vector3d::UnitZ(), 1e-12));
  // Tilting down points the optical axis below the horizon.
  const SE3d tilted = CameraModel::MountedCamera(Eigen::Vector3d::Zero(), 0.2);
  const Eigen::Vector3d axis = tilted.rotation() * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(axis.z(), -std::sin(0.2), 1e-12);
}

}  // namespace
}  // namespace sim
}  // namespace dynojepp

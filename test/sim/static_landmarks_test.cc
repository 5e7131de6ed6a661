#include "dynojepp/sim/static_landmarks.h"

#include <cmath>
#include <set>

#include "dynojepp/map/map_io.h"
#include "gtest/gtest.h"
#include "test/sim/test_grids.h"

namespace dynojepp {
namespace sim {
namespace {

TEST(StaticLandmarksTest, OnFacesWithOutwardNormalsAndUniqueIds) {
  const OccupancyGrid g = LoadOccupancyGrid(testing::WarehouseYaml());
  StaticLandmarkOptions options;
  options.first_track_id = 7;
  const std::vector<StaticLandmark> lms = GenerateStaticLandmarks(g, options);
  ASSERT_GT(lms.size(), 1000u);
  std::set<int> ids;
  const double eps = 1e-6;
  for (size_t i = 0; i < lms.size(); ++i) {
    const StaticLandmark& lm = lms[i];
    EXPECT_EQ(lm.track_id, 7 + static_cast<int>(i));
    ids.insert(lm.track_id);
    const Eigen::Vector3d& p = lm.p_world;
    const Eigen::Vector3d& n = lm.normal_world;
    EXPECT_NEAR(n.norm(), 1.0, 1e-12);
    // Just outside along the normal is free, just inside is occupied.
    EXPECT_FALSE(g.IsOccupiedAt(p.x() + eps * n.x(), p.y() + eps * n.y()))
        << p.transpose();
    EXPECT_TRUE(g.IsOccupiedAt(p.x() - eps * n.x(), p.y() - eps * n.y()))
        << p.transpose();
    EXPECT_TRUE(p.z() == 0.3 || p.z() == 0.8 || p.z() == 1.3 || p.z() == 1.8);
  }
  EXPECT_EQ(ids.size(), lms.size());
  // The south face of shelf R1 west (y = 5.0, x in [2.2, 10.8], 8.6 m long)
  // carries 17 landmark columns (spacing 8.6 / 17 = 0.506 m).
  int count = 0;
  for (const StaticLandmark& lm : lms) {
    if (std::abs(lm.p_world.y() - 5.0) < 1e-9 && lm.p_world.x() > 2.2 &&
        lm.p_world.x() < 10.8 && lm.normal_world.y() < 0 &&
        lm.p_world.z() == 0.3) {
      ++count;
    }
  }
  EXPECT_EQ(count, 17);
  // Deterministic.
  const std::vector<StaticLandmark> again = GenerateStaticLandmarks(g, options);
  ASSERT_EQ(again.size(), lms.size());
  for (size_t i = 0; i < lms.size(); ++i) {
    EXPECT_EQ(again[i].p_world, lms[i].p_world);
  }
}

}  // namespace
}  // namespace sim
}  // namespace dynojepp

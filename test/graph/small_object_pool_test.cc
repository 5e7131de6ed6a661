#include "dynojepp/graph/small_object_pool.h"

#include <cstdint>
#include <cstring>
#include <map>
#include <memory>
#include <random>
#include <thread>
#include <utility>
#include <vector>

#include "Eigen/Core"
#include "ceres/cost_function.h"
#include "dynojepp/factors/static_point_factor.h"
#include "dynojepp/geometry/se3_manifold.h"
#include "dynojepp/graph/directed_cost_function.h"
#include "dynojepp/graph/window.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

size_t Live() { return GetSmallObjectPoolStats().live_objects; }

// Fills `bytes` at p with a pattern of `tag`, and checks it.
void Fill(void* p, size_t bytes, uint8_t tag) { std::memset(p, tag, bytes); }
bool Holds(const void* p, size_t bytes, uint8_t tag) {
  const auto* b = static_cast<const uint8_t*>(p);
  for (size_t i = 0; i < bytes; ++i) {
    if (b[i] != tag) return false;
  }
  return true;
}

TEST(SmallObjectPool, ReusesTheLastFreedSlotOfItsSizeClass) {
  if (!GetSmallObjectPoolStats().pooling) GTEST_SKIP() << "pool bypassed";
  const size_t live = Live();
  void* a = SmallObjectAllocate(100);
  void* other = SmallObjectAllocate(100);
  EXPECT_NE(a, other);
  EXPECT_EQ(Live(), live + 2);
  SmallObjectDeallocate(a, 100);
  // 97..112 bytes share a's 112-byte class; 113 does not.
  void* b = SmallObjectAllocate(97);
  EXPECT_EQ(b, a);
  void* c = SmallObjectAllocate(113);
  EXPECT_NE(c, a);
  EXPECT_NE(c, other);
  SmallObjectDeallocate(b, 97);
  SmallObjectDeallocate(c, 113);
  SmallObjectDeallocate(other, 100);
  EXPECT_EQ(Live(), live);
}

TEST(SmallObjectPool, LiveObjectsAreAlignedAndDisjoint) {
  const size_t live = Live();
  std::mt19937 rng(7);
  std::uniform_int_distribution<size_t> size(1, kSmallObjectMaxBytes + 200);
  std::vector<std::pair<void*, size_t>> objects;
  for (int i = 0; i < 6000; ++i) {
    const size_t bytes = size(rng);
    void* p = SmallObjectAllocate(bytes);
    ASSERT_NE(p, nullptr);
    EXPECT_EQ(reinterpret_cast<uintptr_t>(p) % 16, 0u) << bytes;
    Fill(p, bytes, static_cast<uint8_t>(i));
    objects.emplace_back(p, bytes);
    // Free every third one at once, so that slots get reused.
    if (i % 3 == 2) {
      const auto [q, n] = objects[objects.size() - 2];
      ASSERT_TRUE(Holds(q, n, static_cast<uint8_t>(i - 1)));
      SmallObjectDeallocate(q, n);
      objects.erase(objects.end() - 2);
    }
  }
  // Every object still holds its own pattern: no two overlap.
  for (size_t k = 0; k < objects.size(); ++k) {
    const int i = static_cast<int>(k / 2 * 3 + k % 2 * 2);  // its fill index
    EXPECT_TRUE(
        Holds(objects[k].first, objects[k].second, static_cast<uint8_t>(i)))
        << "object " << k << " of " << objects[k].second << " bytes";
  }
  for (const auto& [p, n] : objects) SmallObjectDeallocate(p, n);
  EXPECT_EQ(Live(), live);
  SmallObjectDeallocate(nullptr, 64);  // ignored
  EXPECT_EQ(Live(), live);
}

TEST(SmallObjectPool, TwoThreadsShareIt) {
  const size_t live = Live();
  auto churn = [](uint8_t tag, bool* ok) {
    std::vector<std::pair<void*, size_t>> held;
    for (int i = 0; i < 20000; ++i) {
      const size_t bytes = 16 + static_cast<size_t>(i % 29) * 16;
      void* p = SmallObjectAllocate(bytes);
      Fill(p, bytes, tag);
      held.emplace_back(p, bytes);
      if (held.size() > 64) {
        for (const auto& [q, n] : held) {
          *ok = *ok && Holds(q, n, tag);
          SmallObjectDeallocate(q, n);
        }
        held.clear();
      }
    }
    for (const auto& [q, n] : held) {
      *ok = *ok && Holds(q, n, tag);
      SmallObjectDeallocate(q, n);
    }
  };
  bool ok_a = true, ok_b = true;
  std::thread a(churn, uint8_t{0xA5}, &ok_a);
  std::thread b(churn, uint8_t{0x5A}, &ok_b);
  a.join();
  b.join();
  EXPECT_TRUE(ok_a);
  EXPECT_TRUE(ok_b);
  EXPECT_EQ(Live(), live);
}

// The window's costs, blocks and its tables' nodes come from the pool, and go
// back to it when the window lets them go.
TEST(SmallObjectPool, ServesTheWindowsCostsAndBlocks) {
  if (!GetSmallObjectPoolStats().pooling) GTEST_SKIP() << "pool bypassed";
  const size_t live = Live();
  {
    Window window;
    const double pose[7] = {0, 0, 0, 1, 0, 0, 0};
    const double point[3] = {1, 2, 3};
    window.AddBlock(
        {'x', 0}, Module::kEstimation, 0, 7, pose, SharedSE3Manifold());
    window.AddBlock({'l', 0}, Module::kEstimation, 0, 3, point);
    // Per block: its storage and its node in the block map.
    EXPECT_EQ(Live(), live + 4);
    ceres::CostFunction* cost = StaticPointFactor::Create(
        Eigen::Vector3d(1, 2, 3), Eigen::Matrix3d::Identity());
    EXPECT_EQ(Live(), live + 5);
    // A directed wrapper (itself pooled) around a pooled cost.
    ceres::CostFunction* directed = new DirectedCostFunction(
        StaticPointFactor::Create(Eigen::Vector3d(1, 2, 3),
                                  Eigen::Matrix3d::Identity()),
        {0});
    EXPECT_EQ(Live(), live + 7);
    size_t before = Live();
    ASSERT_NE(window.AddFactor(Module::kEstimation,
                               cost,
                               nullptr,
                               std::vector<Key>{{'x', 0}, {'l', 0}}),
              nullptr);
    // The factor's node and its block list (and the table's first buckets).
    EXPECT_GE(Live(), before + 2);
    window.AddBlock({'l', 1}, Module::kEstimation, 0, 3, point);
    before = Live();
    ASSERT_NE(window.AddFactor(Module::kEstimation,
                               directed,
                               nullptr,
                               std::vector<Key>{{'x', 0}, {'l', 1}}),
              nullptr);
    EXPECT_GE(Live(), before + 2);
    // Removing a block frees its storage and node, and its factor's cost,
    // node and block list.
    before = Live();
    EXPECT_TRUE(window.RemoveBlock({'l', 0}));
    EXPECT_LE(Live() + 5, before);
  }
  EXPECT_EQ(Live(), live);
}

// Containers with PoolAllocator: small nodes from the pool, large arrays
// from operator new.
TEST(SmallObjectPool, PoolAllocatorServesContainers) {
  if (!GetSmallObjectPoolStats().pooling) GTEST_SKIP() << "pool bypassed";
  const size_t live = Live();
  {
    std::map<int,
             double,
             std::less<int>,
             PoolAllocator<std::pair<const int, double>>>
        map;
    for (int i = 0; i < 100; ++i) map[i] = 0.5 * i;
    EXPECT_EQ(Live(), live + 100);
    std::vector<double, PoolAllocator<double>> big(kSmallObjectMaxBytes);
    EXPECT_EQ(Live(), live + 100);  // 4 KB: not pooled
    std::vector<double, PoolAllocator<double>> small(4, 1.0);
    EXPECT_EQ(Live(), live + 101);
    for (int i = 0; i < 100; ++i) EXPECT_EQ(map.at(i), 0.5 * i);
  }
  EXPECT_EQ(Live(), live);
}

}  // namespace
}  // namespace dynojepp

#include "dynojepp/factors/pooled_huber_loss.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <vector>

#include "ceres/loss_function.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

bool SameBits(double a, double b) {
  return std::memcmp(&a, &b, sizeof(double)) == 0;
}

// Every output equals ceres::HuberLoss's to the bit, on both sides of the
// threshold, at it, and at the extremes (NaN included: it takes the inlier
// branch in both).
TEST(PooledHuberLoss, IsCeresHuberLossBitForBit) {
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const double a : {0.1, 1.0, 1.345, 2.5, 1e-3, 1e3}) {
    const ceres::HuberLoss reference(a);
    const PooledHuberLoss loss(a);
    std::vector<double> samples = {0.0,
                                   1e-300,
                                   a * a,
                                   std::nextafter(a * a, inf),
                                   std::nextafter(a * a, 0.0),
                                   1e300,
                                   inf,
                                   nan};
    for (int i = -40; i <= 40; ++i) samples.push_back(a * a * std::pow(1.3, i));
    for (const double s : samples) {
      double want[3], got[3];
      reference.Evaluate(s, want);
      loss.Evaluate(s, got);
      for (int k = 0; k < 3; ++k) {
        EXPECT_TRUE(SameBits(got[k], want[k]))
            << "a " << a << " s " << s << " rho[" << k << "] " << got[k]
            << " vs Ceres " << want[k];
      }
    }
  }
}

TEST(PooledHuberLoss, ComesFromThePool) {
  if (!GetSmallObjectPoolStats().pooling) GTEST_SKIP() << "pool bypassed";
  const size_t live = GetSmallObjectPoolStats().live_objects;
  std::unique_ptr<ceres::LossFunction> loss(new PooledHuberLoss(1.0));
  EXPECT_EQ(GetSmallObjectPoolStats().live_objects, live + 1);
  loss.reset();
  EXPECT_EQ(GetSmallObjectPoolStats().live_objects, live);
}

}  // namespace
}  // namespace dynojepp

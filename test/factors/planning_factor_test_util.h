// Test helper for the planning factors: compares a cost function's Jacobians
// with central differences of its own residuals (an independent reference:
// it only calls Evaluate without Jacobians).
#ifndef DYNOJEPP_TEST_FACTORS_PLANNING_FACTOR_TEST_UTIL_H_
#define DYNOJEPP_TEST_FACTORS_PLANNING_FACTOR_TEST_UTIL_H_

#include <memory>
#include <vector>

#include "Eigen/Core"
#include "ceres/cost_function.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace testing_util {

using Blocks = std::vector<std::vector<double>>;

inline Eigen::VectorXd Residuals(const ceres::CostFunction& cost,
                                 const Blocks& blocks) {
  std::vector<const double*> ptrs;
  for (const auto& b : blocks) ptrs.push_back(b.data());
  Eigen::VectorXd r(cost.num_residuals());
  EXPECT_TRUE(cost.Evaluate(ptrs.data(), r.data(), nullptr));
  return r;
}

// Asserts |J_analytic - J_numeric| <= tol (elementwise, absolute) for every
// block. Returns the largest difference seen.
inline double ExpectJacobiansMatchNumeric(const ceres::CostFunction& cost,
                                          const Blocks& blocks,
                                          double tol = 1e-6,
                                          double h = 1e-6) {
  const int nr = cost.num_residuals();
  const auto& sizes = cost.parameter_block_sizes();
  EXPECT_EQ(sizes.size(), blocks.size());
  std::vector<const double*> ptrs;
  for (const auto& b : blocks) ptrs.push_back(b.data());
  std::vector<
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>
      jac(blocks.size());
  std::vector<double*> jptrs;
  for (size_t i = 0; i < blocks.size(); ++i) {
    jac[i].setConstant(nr, sizes[i], 1e300);
    jptrs.push_back(jac[i].data());
  }
  Eigen::VectorXd r(nr);
  EXPECT_TRUE(cost.Evaluate(ptrs.data(), r.data(), jptrs.data()));
  double worst = 0.0;
  for (size_t i = 0; i < blocks.size(); ++i) {
    for (int j = 0; j < sizes[i]; ++j) {
      Blocks plus = blocks;
      Blocks minus = blocks;
      plus[i][j] += h;
      minus[i][j] -= h;
      const Eigen::VectorXd numeric =
          (Residuals(cost, plus) - Residuals(cost, minus)) / (2 * h);
      for (int k = 0; k < nr; ++k) {
        const double diff = std::abs(jac[i](k, j) - numeric[k]);
        worst = std::max(worst, diff);
        EXPECT_NEAR(jac[i](k, j), numeric[k], tol)
            << "block " << i << " coordinate " << j << " residual " << k;
      }
    }
  }
  return worst;
}

}  // namespace testing_util
}  // namespace dynojepp

#endif  // DYNOJEPP_TEST_FACTORS_PLANNING_FACTOR_TEST_UTIL_H_

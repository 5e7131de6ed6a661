#include "dynojepp/graph/directed_cost_function.h"

#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "ceres/ceres.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

// A nonlinear cost over blocks of sizes 2, 3 and 1 with 4 residuals.
struct Coupled {
  template <typename T>
  bool operator()(const T* a, const T* b, const T* c, T* r) const {
    r[0] = sin(a[0]) * b[1] + c[0] * c[0];
    r[1] = a[1] * b[0] - exp(b[2] * T(0.3));
    r[2] = a[0] * a[1] * c[0] + b[2];
    r[3] = cos(b[0] + c[0]) - a[1];
    return true;
  }
};

ceres::CostFunction* NewCoupled() {
  return new ceres::AutoDiffCostFunction<Coupled, 4, 2, 3, 1>(new Coupled);
}

struct Evaluation {
  std::vector<double> residuals;
  std::vector<std::vector<double>> jacobians;
};

// Evaluates with the Jacobians of `requested` blocks, each pre-filled with a
// sentinel so that a block left unwritten shows.
Evaluation EvaluateWith(const ceres::CostFunction& cost,
                        const std::vector<const double*>& params,
                        const std::vector<bool>& requested) {
  Evaluation e;
  e.residuals.assign(cost.num_residuals(), 0.0);
  const auto& sizes = cost.parameter_block_sizes();
  e.jacobians.resize(sizes.size());
  std::vector<double*> ptrs(sizes.size(), nullptr);
  for (size_t i = 0; i < sizes.size(); ++i) {
    e.jacobians[i].assign(cost.num_residuals() * sizes[i],
                          std::numeric_limits<double>::quiet_NaN());
    if (requested[i]) ptrs[i] = e.jacobians[i].data();
  }
  EXPECT_TRUE(cost.Evaluate(params.data(), e.residuals.data(), ptrs.data()));
  return e;
}

TEST(DirectedCostFunctionTest, ZeroesSourcesAndKeepsEverythingElse) {
  const double a[2] = {0.3, -1.2};
  const double b[3] = {0.7, 2.0, -0.4};
  const double c[1] = {1.5};
  const std::vector<const double*> params = {a, b, c};

  std::unique_ptr<ceres::CostFunction> inner(NewCoupled());
  const DirectedCostFunction directed(NewCoupled(), {0, 2});
  EXPECT_EQ(directed.num_residuals(), 4);
  EXPECT_EQ(directed.parameter_block_sizes(), inner->parameter_block_sizes());

  const std::vector<std::vector<bool>> requests = {{true, true, true},
                                                   {true, false, false},
                                                   {false, true, false},
                                                   {false, false, true},
                                                   {false, false, false}};
  for (const auto& requested : requests) {
    const Evaluation ref = EvaluateWith(*inner, params, {true, true, true});
    const Evaluation got = EvaluateWith(directed, params, requested);
    EXPECT_EQ(got.residuals, ref.residuals);
    for (int block = 0; block < 3; ++block) {
      if (!requested[block]) continue;
      for (size_t k = 0; k < got.jacobians[block].size(); ++k) {
        if (directed.IsSource(block)) {
          EXPECT_EQ(got.jacobians[block][k], 0.0) << block << "," << k;
        } else {
          EXPECT_EQ(got.jacobians[block][k], ref.jacobians[block][k]);
        }
      }
    }
  }
  // Residual-only evaluation.
  double r[4];
  ASSERT_TRUE(directed.Evaluate(params.data(), r, nullptr));
  const Evaluation ref = EvaluateWith(*inner, params, {false, false, false});
  for (int i = 0; i < 4; ++i) EXPECT_EQ(r[i], ref.residuals[i]);
}

TEST(DirectedCostFunctionTest, NoCrossTermsInTheProblemJacobian) {
  double a[2] = {0.3, -1.2};
  double b[3] = {0.7, 2.0, -0.4};
  double c[1] = {1.5};
  ceres::Problem problem;
  problem.AddResidualBlock(
      MakeDirected(NewCoupled(), {0, 2}), nullptr, a, b, c);
  ceres::Problem::EvaluateOptions options;
  options.parameter_blocks = {a, b, c};
  ceres::CRSMatrix jacobian;
  double cost = 0.0;
  ASSERT_TRUE(problem.Evaluate(options, &cost, nullptr, nullptr, &jacobian));
  // Columns 0-1 (a) and 5 (c) are the sources; only b's columns 2-4 may hold
  // non-zero values.
  int nonzero_b = 0;
  for (int row = 0; row < jacobian.num_rows; ++row) {
    for (int k = jacobian.rows[row]; k < jacobian.rows[row + 1]; ++k) {
      const int col = jacobian.cols[k];
      if (col < 2 || col == 5) {
        EXPECT_EQ(jacobian.values[k], 0.0) << "row " << row << " col " << col;
      } else if (jacobian.values[k] != 0.0) {
        ++nonzero_b;
      }
    }
  }
  EXPECT_GT(nonzero_b, 0);
}

TEST(DirectedCostFunctionTest, DoesNotOwnWhenAskedNotTo) {
  std::unique_ptr<ceres::CostFunction> inner(NewCoupled());
  {
    DirectedCostFunction directed(
        inner.get(), {1}, ceres::DO_NOT_TAKE_OWNERSHIP);
    EXPECT_EQ(&directed.inner(), inner.get());
  }
  EXPECT_EQ(inner->num_residuals(), 4);  // Still alive.
}

TEST(DirectedCostFunctionDeathTest, RejectsInvalidSources) {
  EXPECT_DEATH(DirectedCostFunction(NewCoupled(), {3}), "invalid or repeated");
  EXPECT_DEATH(DirectedCostFunction(NewCoupled(), {1, 1}),
               "invalid or repeated");
}

}  // namespace
}  // namespace dynojepp

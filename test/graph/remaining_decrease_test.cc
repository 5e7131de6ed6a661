#include "dynojepp/graph/remaining_decrease.h"

#include <cmath>
#include <random>
#include <vector>

#include "ceres/ceres.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

ceres::IterationSummary Iteration(int i, double cost_change, bool ok = true) {
  ceres::IterationSummary s;
  s.iteration = i;
  s.cost_change = cost_change;
  s.step_is_successful = ok;
  return s;
}

// The tail c^2 / (c_prev - c) by hand, on the decreases of a bench step
// (README "Performance", session 7).
TEST(RemainingDecreaseCallbackTest, EndsOnTheGeometricTail) {
  RemainingDecreaseCallback callback(0.01);
  EXPECT_EQ(callback(Iteration(0, 0.0)), ceres::SOLVER_CONTINUE);
  EXPECT_EQ(callback(Iteration(1, 20.8)), ceres::SOLVER_CONTINUE);
  EXPECT_LT(callback.last_estimate(), 0.0);  // one decrease: no ratio yet
  // 0.33^2 / (20.8 - 0.33) = 0.00532.
  EXPECT_EQ(callback(Iteration(2, 0.33)), ceres::SOLVER_TERMINATE_SUCCESSFULLY);
  EXPECT_NEAR(callback.last_estimate(), 0.33 * 0.33 / (20.8 - 0.33), 1e-15);
  EXPECT_TRUE(callback.terminated());

  // A new solve starts over; 1.0^2 / (20 - 1) = 0.0526 is above 0.01, then
  // 0.05^2 / (1 - 0.05) = 0.00263 is not.
  EXPECT_EQ(callback(Iteration(0, 0.0)), ceres::SOLVER_CONTINUE);
  EXPECT_FALSE(callback.terminated());
  EXPECT_EQ(callback(Iteration(1, 20.0)), ceres::SOLVER_CONTINUE);
  EXPECT_EQ(callback(Iteration(2, 1.0)), ceres::SOLVER_CONTINUE);
  EXPECT_NEAR(callback.last_estimate(), 1.0 / 19.0, 1e-15);
  EXPECT_EQ(callback(Iteration(3, 0.05)), ceres::SOLVER_TERMINATE_SUCCESSFULLY);
}

TEST(RemainingDecreaseCallbackTest, SlowOrFailedStepsNeverEndTheSolve) {
  RemainingDecreaseCallback callback(1.0);
  EXPECT_EQ(callback(Iteration(0, 0.0)), ceres::SOLVER_CONTINUE);
  EXPECT_EQ(callback(Iteration(1, 1e-3)), ceres::SOLVER_CONTINUE);
  // Ratio 0.9 > max_ratio 0.5: slow convergence, however small the steps.
  EXPECT_EQ(callback(Iteration(2, 0.9e-3)), ceres::SOLVER_CONTINUE);
  EXPECT_LT(callback.last_estimate(), 0.0);
  // Rejected steps are skipped: the ratio is against the last accepted one.
  EXPECT_EQ(callback(Iteration(3, 1e-9, false)), ceres::SOLVER_CONTINUE);
  EXPECT_EQ(callback(Iteration(4, 1e-4)), ceres::SOLVER_TERMINATE_SUCCESSFULLY);
  EXPECT_NEAR(callback.last_estimate(), 1e-8 / (0.9e-3 - 1e-4), 1e-18);

  // A cost increase (non-monotonic steps) or a zero decrease does not count.
  EXPECT_EQ(callback(Iteration(0, 0.0)), ceres::SOLVER_CONTINUE);
  EXPECT_EQ(callback(Iteration(1, 5.0)), ceres::SOLVER_CONTINUE);
  EXPECT_EQ(callback(Iteration(2, -1.0)), ceres::SOLVER_CONTINUE);
  EXPECT_EQ(callback(Iteration(3, 0.0)), ceres::SOLVER_CONTINUE);
  EXPECT_LT(callback.last_estimate(), 0.0);

  // Off: tolerance 0 or NaN.
  for (double off : {0.0, std::nan("")}) {
    RemainingDecreaseCallback never(off);
    EXPECT_EQ(never(Iteration(0, 0.0)), ceres::SOLVER_CONTINUE);
    EXPECT_EQ(never(Iteration(1, 10.0)), ceres::SOLVER_CONTINUE);
    EXPECT_EQ(never(Iteration(2, 1e-12)), ceres::SOLVER_CONTINUE);
    EXPECT_FALSE(never.terminated());
  }
}

// y = exp(m x + c) + noise.
struct ExpResidual {
  ExpResidual(double x, double y) : x(x), y(y) {}
  template <typename T>
  bool operator()(const T* m, const T* c, T* r) const {
    r[0] = T(y) - exp(m[0] * T(x) + c[0]);
    return true;
  }
  double x, y;
};

struct Fit {
  double m = 0.0, c = 0.0;
  ceres::Solver::Summary summary;
};

Fit SolveFit(const std::vector<double>& xs,
             const std::vector<double>& ys,
             ceres::IterationCallback* callback) {
  Fit fit;
  ceres::Problem problem;
  for (size_t i = 0; i < xs.size(); ++i) {
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<ExpResidual, 1, 1, 1>(
            new ExpResidual(xs[i], ys[i])),
        nullptr,
        &fit.m,
        &fit.c);
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-16;
  options.max_num_iterations = 200;
  if (callback != nullptr) options.callbacks.push_back(callback);
  ceres::Solve(options, &problem, &fit.summary);
  return fit;
}

// In a real Ceres solve: it ends the solve early, keeps the accepted iterate
// and leaves less than its tolerance of the converged cost to gain.
TEST(RemainingDecreaseCallbackTest, EndsACeresSolveWithinTheTolerance) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.2);
  std::vector<double> xs, ys;
  for (int i = 0; i < 200; ++i) {
    xs.push_back(5.0 * i / 200.0);
    ys.push_back(std::exp(0.3 * xs.back() + 0.1) + noise(rng));
  }
  const Fit reference = SolveFit(xs, ys, nullptr);
  ASSERT_EQ(reference.summary.termination_type, ceres::CONVERGENCE);
  for (double tolerance : {1e-2, 1e-4, 1e-6}) {
    RemainingDecreaseCallback callback(tolerance);
    const Fit fit = SolveFit(xs, ys, &callback);
    EXPECT_EQ(fit.summary.termination_type, ceres::USER_SUCCESS) << tolerance;
    EXPECT_TRUE(callback.terminated());
    EXPECT_LE(callback.last_estimate(), tolerance);
    EXPECT_LT(fit.summary.iterations.size(),
              reference.summary.iterations.size())
        << tolerance;
    // The user's blocks hold the last accepted iterate.
    EXPECT_EQ(fit.summary.final_cost, fit.summary.iterations.back().cost);
    const double left = fit.summary.final_cost - reference.summary.final_cost;
    EXPECT_GE(left, -1e-12);
    EXPECT_LE(left, tolerance) << "tolerance " << tolerance;
  }
}

}  // namespace
}  // namespace dynojepp

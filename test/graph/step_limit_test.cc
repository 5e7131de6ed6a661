#include "dynojepp/graph/step_limit.h"

#include <cmath>
#include <vector>

#include "ceres/ceres.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

ceres::IterationSummary Iteration(int i, bool successful) {
  ceres::IterationSummary s;
  s.iteration = i;
  s.step_is_successful = successful;
  return s;
}

// Ceres reports iteration 0 as successful; it is not a step.
TEST(SuccessfulStepLimitCallbackTest, CountsAcceptedStepsOnly) {
  SuccessfulStepLimitCallback one(1);
  EXPECT_EQ(one(Iteration(0, true)), ceres::SOLVER_CONTINUE);
  EXPECT_EQ(one.successful_steps(), 0);
  EXPECT_EQ(one(Iteration(1, false)), ceres::SOLVER_CONTINUE);
  EXPECT_EQ(one(Iteration(2, false)), ceres::SOLVER_CONTINUE);
  EXPECT_FALSE(one.terminated());
  EXPECT_EQ(one(Iteration(3, true)), ceres::SOLVER_TERMINATE_SUCCESSFULLY);
  EXPECT_EQ(one.successful_steps(), 1);
  EXPECT_TRUE(one.terminated());
  // A new solve starts over.
  EXPECT_EQ(one(Iteration(0, true)), ceres::SOLVER_CONTINUE);
  EXPECT_FALSE(one.terminated());
  EXPECT_EQ(one.successful_steps(), 0);
  EXPECT_EQ(one(Iteration(1, true)), ceres::SOLVER_TERMINATE_SUCCESSFULLY);

  SuccessfulStepLimitCallback three(3);
  EXPECT_EQ(three(Iteration(0, true)), ceres::SOLVER_CONTINUE);
  EXPECT_EQ(three(Iteration(1, true)), ceres::SOLVER_CONTINUE);
  EXPECT_EQ(three(Iteration(2, false)), ceres::SOLVER_CONTINUE);
  EXPECT_EQ(three(Iteration(3, true)), ceres::SOLVER_CONTINUE);
  EXPECT_EQ(three(Iteration(4, true)), ceres::SOLVER_TERMINATE_SUCCESSFULLY);
  EXPECT_EQ(three.successful_steps(), 3);

  for (int off : {0, -1}) {
    SuccessfulStepLimitCallback never(off);
    EXPECT_EQ(never(Iteration(0, true)), ceres::SOLVER_CONTINUE);
    for (int i = 1; i < 50; ++i) {
      EXPECT_EQ(never(Iteration(i, true)), ceres::SOLVER_CONTINUE);
    }
    EXPECT_FALSE(never.terminated());
  }
}

// y = exp(m x), fitted from far away so that an undamped first step
// overshoots.
struct ExpResidual {
  ExpResidual(double x, double y) : x(x), y(y) {}
  template <typename T>
  bool operator()(const T* m, T* r) const {
    r[0] = T(y) - exp(m[0] * T(x));
    return true;
  }
  double x, y;
};

struct Fit {
  double m = 0.0;
  ceres::Solver::Summary summary;
};

Fit SolveFit(double m0, int max_iterations, ceres::IterationCallback* cb) {
  Fit fit;
  fit.m = m0;
  ceres::Problem problem;
  for (int i = 0; i <= 20; ++i) {
    const double x = 0.25 * i;
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<ExpResidual, 1, 1>(
            new ExpResidual(x, std::exp(0.3 * x))),
        nullptr,
        &fit.m);
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.initial_trust_region_radius = 1e12;  // Gauss-Newton steps
  options.max_trust_region_radius = 1e16;
  options.max_num_iterations = max_iterations;
  if (cb != nullptr) options.callbacks.push_back(cb);
  ceres::Solve(options, &problem, &fit.summary);
  return fit;
}

int Rejected(const ceres::Solver::Summary& s) {
  int n = 0;
  for (size_t i = 1; i < s.iterations.size(); ++i) {
    n += s.iterations[i].step_is_successful ? 0 : 1;
  }
  return n;
}

// Where Gauss-Newton's first step is rejected, max_num_iterations = 1
// returns the initial point; the step limit retries until one step is
// accepted and keeps it.
TEST(SuccessfulStepLimitCallbackTest, RetriesARejectedFirstStep) {
  // From m = -1.5 the Gauss-Newton step overshoots to m ~ 2 (cost up).
  const double m0 = -1.5;
  const Fit capped = SolveFit(m0, 1, nullptr);
  ASSERT_EQ(Rejected(capped.summary), 1);
  EXPECT_EQ(capped.m, m0);
  EXPECT_EQ(capped.summary.final_cost, capped.summary.initial_cost);

  SuccessfulStepLimitCallback limit(1);
  const Fit fit = SolveFit(m0, 50, &limit);
  EXPECT_EQ(fit.summary.termination_type, ceres::USER_SUCCESS);
  EXPECT_TRUE(limit.terminated());
  EXPECT_EQ(limit.successful_steps(), 1);
  EXPECT_GE(Rejected(fit.summary), 1);
  EXPECT_EQ(fit.summary.num_successful_steps, 1 + 1);  // + iteration 0
  EXPECT_LT(fit.summary.final_cost, fit.summary.initial_cost);
  EXPECT_NE(fit.m, m0);

  // Without rejections it is one iteration: the same as the cap.
  SuccessfulStepLimitCallback again(1);
  const Fit near = SolveFit(0.25, 50, &again);
  const Fit near_capped = SolveFit(0.25, 1, nullptr);
  EXPECT_EQ(Rejected(near.summary), 0);
  EXPECT_EQ(near.summary.iterations.size(), 2u);
  EXPECT_EQ(near.m, near_capped.m);
}

}  // namespace
}  // namespace dynojepp

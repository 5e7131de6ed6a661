#include "dynojepp/graph/source_snapshot.h"

#include <vector>

#include "ceres/ceres.h"
#include "dynojepp/graph/directed_cost_function.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

// r = b - a - 1 over two 1D blocks, recording the pointers and values it was
// evaluated with.
class RecordingCost final : public ceres::SizedCostFunction<1, 1, 1> {
 public:
  struct Call {
    const double* a;
    const double* b;
    double a_value;
    double b_value;
    bool jacobians;
  };
  bool Evaluate(double const* const* p,
                double* r,
                double** jacobians) const override {
    calls.push_back({p[0], p[1], p[0][0], p[1][0], jacobians != nullptr});
    r[0] = p[1][0] - p[0][0] - 1.0;
    if (jacobians != nullptr) {
      if (jacobians[0] != nullptr) jacobians[0][0] = -1.0;
      if (jacobians[1] != nullptr) jacobians[1][0] = 1.0;
    }
    return true;
  }
  mutable std::vector<Call> calls;
};

class RecordingCallback final : public ceres::EvaluationCallback {
 public:
  RecordingCallback(const double* a, const double* b) : a_(a), b_(b) {}
  void PrepareForEvaluation(bool evaluate_jacobians, bool) override {
    user_values.push_back({*a_, *b_});
  }
  std::vector<std::vector<double>> user_values;

 private:
  const double* a_;
  const double* b_;
};

// The facts about Ceres that SourceSnapshot relies on (Ceres 2.1): with an
// evaluation callback the user's blocks hold the evaluation point when
// PrepareForEvaluation runs, but Evaluate receives pointers into Ceres' own
// state, so frozen copies cannot be looked up by the pointers Evaluate sees.
TEST(CeresEvaluationContractTest, UserBlocksHoldThePointEvaluatePointersDoNot) {
  double a = 0.0;
  double b = 3.0;
  RecordingCallback callback(&a, &b);
  ceres::Problem::Options options;
  options.evaluation_callback = &callback;
  ceres::Problem problem(options);
  auto* cost = new RecordingCost;
  problem.AddResidualBlock(cost, nullptr, &a, &b);
  ceres::Solver::Options solver_options;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  ASSERT_EQ(callback.user_values.size(), cost->calls.size());
  ASSERT_GE(cost->calls.size(), 3u);
  for (size_t i = 0; i < cost->calls.size(); ++i) {
    const RecordingCost::Call& call = cost->calls[i];
    EXPECT_EQ(callback.user_values[i][0], call.a_value) << i;
    EXPECT_EQ(callback.user_values[i][1], call.b_value) << i;
    EXPECT_NE(call.a, &a) << i;
    EXPECT_NE(call.b, &b) << i;
  }
}

// r = b - a - 1, for the snapshot tests.
struct Step {
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    r[0] = b[0] - a[0] - T(1.0);
    return true;
  }
};

ceres::CostFunction* NewStep() {
  return new ceres::AutoDiffCostFunction<Step, 1, 1, 1>(new Step);
}

double EvaluateResidual(ceres::Problem* problem, ceres::ResidualBlockId id) {
  double cost = 0.0;
  double r = 0.0;
  EXPECT_TRUE(problem->EvaluateResidualBlock(id, false, &cost, &r, nullptr));
  return r;
}

TEST(SourceSnapshotTest, BoundFactorsReadFrozenSourcesOnlyWhileEngaged) {
  double a = 1.0;
  double b = 5.0;
  SourceSnapshot snapshot;
  ceres::Problem problem;
  const ceres::ResidualBlockId id = problem.AddResidualBlock(
      MakeDirected(NewStep(), {0}, &snapshot), nullptr, &a, &b);
  EXPECT_DOUBLE_EQ(EvaluateResidual(&problem, id), 3.0);
  ASSERT_TRUE(snapshot.Engage(problem));
  EXPECT_EQ(snapshot.num_tracked_blocks(), 1);
  a = 2.0;  // The source moves; the factor still sees a = 1.
  b = 6.0;  // Targets are always live.
  EXPECT_DOUBLE_EQ(EvaluateResidual(&problem, id), 4.0);
  EXPECT_DOUBLE_EQ(snapshot.Refreeze(), 1.0);
  EXPECT_DOUBLE_EQ(EvaluateResidual(&problem, id), 3.0);
  // Per-solve mode: a Jacobian evaluation does not refresh the copies.
  a = 4.0;
  snapshot.PrepareForEvaluation(true, true);
  EXPECT_DOUBLE_EQ(EvaluateResidual(&problem, id), 3.0);
  // Per-linearisation mode: it does.
  snapshot.set_refresh_at_linearisation(true);
  snapshot.PrepareForEvaluation(true, true);
  EXPECT_DOUBLE_EQ(EvaluateResidual(&problem, id), 1.0);
  snapshot.Disengage();
  a = 0.0;
  EXPECT_DOUBLE_EQ(EvaluateResidual(&problem, id), 5.0);
}

TEST(SourceSnapshotTest, FactorAddedAfterEngageFailsItsEvaluation) {
  double a = 1.0;
  double b = 5.0;
  double c = 7.0;
  SourceSnapshot snapshot;
  ceres::Problem problem;
  problem.AddResidualBlock(
      MakeDirected(NewStep(), {0}, &snapshot), nullptr, &a, &b);
  ASSERT_TRUE(snapshot.Engage(problem));
  const ceres::ResidualBlockId late = problem.AddResidualBlock(
      MakeDirected(NewStep(), {0}, &snapshot), nullptr, &b, &c);
  double cost = 0.0;
  EXPECT_FALSE(
      problem.EvaluateResidualBlock(late, false, &cost, nullptr, nullptr));
}

// Engaged over some of the problem's residual blocks, the snapshot binds
// the directed factors among them alone: an unlisted one fails its
// evaluation meanwhile, as one added after Engage does.
TEST(SourceSnapshotTest, EngagesOnlyTheListedResidualBlocks) {
  double a = 1.0, b = 5.0, c = 2.0, d = 9.0;
  SourceSnapshot snapshot;
  ceres::Problem problem;
  const ceres::ResidualBlockId listed = problem.AddResidualBlock(
      MakeDirected(NewStep(), {0}, &snapshot), nullptr, &a, &b);
  const ceres::ResidualBlockId other = problem.AddResidualBlock(
      MakeDirected(NewStep(), {0}, &snapshot), nullptr, &c, &d);
  problem.AddResidualBlock(NewStep(), nullptr, &b, &d);
  const std::vector<ceres::ResidualBlockId> ids = {listed};
  ASSERT_TRUE(snapshot.Engage(problem, ids));
  EXPECT_EQ(snapshot.num_tracked_blocks(), 1);
  a = 3.0;
  c = 4.0;
  EXPECT_DOUBLE_EQ(EvaluateResidual(&problem, listed), 3.0);  // a frozen at 1
  double cost = 0.0;
  EXPECT_FALSE(
      problem.EvaluateResidualBlock(other, false, &cost, nullptr, nullptr));
  // Engage(problem): every residual block.
  ASSERT_TRUE(snapshot.Engage(problem));
  EXPECT_EQ(snapshot.num_tracked_blocks(), 2);
  c = 0.0;
  EXPECT_DOUBLE_EQ(EvaluateResidual(&problem, other), 4.0);  // c frozen at 4
  snapshot.Disengage();
}

TEST(SourceSnapshotTest, RejectsASharedCostFunctionWithDifferentSources) {
  double a = 1.0, b = 2.0, c = 3.0;
  SourceSnapshot snapshot;
  ceres::Problem::Options options;
  options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(options);
  std::unique_ptr<ceres::CostFunction> shared(
      MakeDirected(NewStep(), {0}, &snapshot));
  problem.AddResidualBlock(shared.get(), nullptr, &a, &b);
  problem.AddResidualBlock(shared.get(), nullptr, &b, &c);
  std::string error;
  EXPECT_FALSE(snapshot.Engage(problem, &error));
  EXPECT_NE(error.find("shared"), std::string::npos);
  EXPECT_FALSE(snapshot.engaged());
}

}  // namespace
}  // namespace dynojepp

#include "dynojepp/graph/flow_policy.h"

#include "ceres/ceres.h"
#include "dynojepp/graph/directed_cost_function.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

using M = Module;

TEST(FlowPolicyTest, NamesRoundTrip) {
  for (FlowConfig c : AllFlowConfigs()) {
    ASSERT_TRUE(ParseFlowConfig(FlowConfigName(c)).has_value());
    EXPECT_EQ(*ParseFlowConfig(FlowConfigName(c)), c);
  }
  EXPECT_FALSE(ParseFlowConfig("Directed").has_value());
  EXPECT_FALSE(ParseFlowConfig("").has_value());
}

TEST(FlowPolicyTest, SourcesOfThePaperFactors) {
  // Planning motion model at the first step: X_k, v_k (estimated/known),
  // x_{k+1}, v_{k+1}, a_k (planned).
  const std::vector<M> motion = {M::kEstimation, M::kEstimation, M::kPlanning,
                                 M::kPlanning, M::kPlanning};
  EXPECT_EQ(SourceBlocks(FlowConfig::kDirected, M::kPlanning, motion),
            (std::vector<int>{0, 1}));
  EXPECT_TRUE(SourceBlocks(FlowConfig::kUndirected, M::kPlanning, motion).empty());
  // Prediction smoothing over estimated H_{k-1}, H_k and predicted H_{k+1}.
  const std::vector<M> smoothing = {M::kEstimation, M::kEstimation, M::kPrediction};
  EXPECT_EQ(SourceBlocks(FlowConfig::kDecoupled, M::kPrediction, smoothing),
            (std::vector<int>{0, 1}));
  // Dynamic obstacle factor (planning) and its cooperative twin (prediction).
  const std::vector<M> obstacle = {M::kPlanning, M::kPrediction};
  EXPECT_EQ(SourceBlocks(FlowConfig::kCooperative, M::kPlanning, obstacle),
            (std::vector<int>{1}));
  EXPECT_EQ(SourceBlocks(FlowConfig::kCooperative, M::kPrediction, obstacle),
            (std::vector<int>{0}));
  // A factor inside one module is never directed.
  EXPECT_TRUE(SourceBlocks(FlowConfig::kDirected, M::kEstimation,
                           {M::kEstimation, M::kEstimation})
                  .empty());
}

struct Diff {
  template <typename T>
  bool operator()(const T* a, const T* b, T* r) const {
    r[0] = b[0] - a[0];
    return true;
  }
};

TEST(FlowPolicyTest, AdderWrapsOnlyCrossModuleFactors) {
  for (FlowConfig config : AllFlowConfigs()) {
    DirectedSolver solver;
    Window window;
    const double one = 1.0, two = 2.0, four = 4.0;
    double* x = window.AddBlock({'x', 0}, M::kEstimation, 0, 1, &one);
    double* y = window.AddBlock({'x', 1}, M::kEstimation, 1, 1, &two);
    double* z = window.AddBlock({'u', 1}, M::kPlanning, 1, 1, &four);
    AddFactorFn add = MakeFlowAddFactorFn(config, &solver, &window, 7);
    auto* cost = new ceres::AutoDiffCostFunction<Diff, 1, 1, 1>(new Diff);
    const auto inner_id = add(M::kEstimation, cost, nullptr, {x, y});
    EXPECT_EQ(window.problem().GetCostFunctionForResidualBlock(inner_id), cost);
    EXPECT_FALSE(window.Factor(inner_id)->directed);
    EXPECT_EQ(window.Factor(inner_id)->frame, 7);
    const auto cross_id = add(
        M::kPlanning, new ceres::AutoDiffCostFunction<Diff, 1, 1, 1>(new Diff),
        nullptr, {y, z});
    const auto* wrapped = dynamic_cast<const DirectedCostFunction*>(
        window.problem().GetCostFunctionForResidualBlock(cross_id));
    if (config == FlowConfig::kUndirected) {
      EXPECT_EQ(wrapped, nullptr);
      EXPECT_FALSE(window.Factor(cross_id)->directed);
    } else {
      ASSERT_NE(wrapped, nullptr) << FlowConfigName(config);
      EXPECT_EQ(wrapped->source_blocks(), (std::vector<int>{0}));
      EXPECT_TRUE(window.Factor(cross_id)->directed);
      // Made through the solver: with the default policy the planning block
      // converges for the frozen source and the source does not move.
      ceres::Solver::Options options = solver.SolverOptions();
      options.logging_type = ceres::SILENT;
      const SolveReport report = solver.Solve(options, &window.problem());
      ASSERT_TRUE(report.usable()) << report.message;
      EXPECT_NEAR(*z, *y, 1e-6);
      EXPECT_NEAR(*y - *x, 0.0, 1e-6);
    }
    // A block the window does not know: rejected, not added.
    double stranger = 0.0;
    EXPECT_EQ(add(M::kPlanning,
                  new ceres::AutoDiffCostFunction<Diff, 1, 1, 1>(new Diff),
                  nullptr, {z, &stranger}),
              nullptr);
  }
}

}  // namespace
}  // namespace dynojepp

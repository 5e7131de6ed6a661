#include "dynojepp/graph/flow_policy.h"

#include <map>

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
  double x = 1.0, y = 2.0, z = 4.0;
  std::map<const double*, Module> modules = {
      {&x, M::kEstimation}, {&y, M::kEstimation}, {&z, M::kPlanning}};
  for (FlowConfig config : AllFlowConfigs()) {
    ceres::Problem problem;
    AddFactorFn add = MakePolicyAdder(
        &problem, config, [&](const double* b) { return modules.at(b); });
    auto* cost = new ceres::AutoDiffCostFunction<Diff, 1, 1, 1>(new Diff);
    const auto inner_id = add(M::kEstimation, cost, nullptr, {&x, &y});
    EXPECT_EQ(problem.GetCostFunctionForResidualBlock(inner_id), cost);
    const auto cross_id = add(
        M::kPlanning, new ceres::AutoDiffCostFunction<Diff, 1, 1, 1>(new Diff),
        nullptr, {&y, &z});
    const auto* wrapped = dynamic_cast<const DirectedCostFunction*>(
        problem.GetCostFunctionForResidualBlock(cross_id));
    if (config == FlowConfig::kUndirected) {
      EXPECT_EQ(wrapped, nullptr);
    } else {
      ASSERT_NE(wrapped, nullptr) << FlowConfigName(config);
      EXPECT_EQ(wrapped->source_blocks(), (std::vector<int>{0}));
    }
  }
}

}  // namespace
}  // namespace dynojepp

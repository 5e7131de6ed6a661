#include "dynojepp/graph/window.h"

#include <memory>
#include <vector>

#include "ceres/autodiff_cost_function.h"
#include "ceres/solver.h"
#include "dynojepp/geometry/se3_manifold.h"
#include "dynojepp/graph/directed_cost_function.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

// r = x1 - x0 - d (1D).
struct Difference {
  explicit Difference(double d) : d(d) {}
  template <typename T>
  bool operator()(const T* x0, const T* x1, T* r) const {
    r[0] = x1[0] - x0[0] - T(d);
    return true;
  }
  double d;
};

ceres::CostFunction* MakeDifference(double d) {
  return new ceres::AutoDiffCostFunction<Difference, 1, 1, 1>(
      new Difference(d));
}

TEST(Window, BlocksCarryTheirTags) {
  Window w;
  const double x = 1.0;
  double pose[7] = {0, 0, 0, 0, 0, 0, 1};
  double* a = w.AddBlock(
      {'x', 3}, Module::kEstimation, 3, 7, pose, SharedSE3Manifold());
  double* b = w.AddBlock({'p', 1, 4}, Module::kPrediction, 4, 1, &x);
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(w.AddBlock({'x', 3}, Module::kEstimation, 3, 1, &x), nullptr);
  EXPECT_EQ(w.Find({'x', 3})->tangent_size, 6);
  EXPECT_EQ(w.Find({'x', 3})->manifold, SharedSE3Manifold());
  EXPECT_EQ(w.FindByData(b)->module, Module::kPrediction);
  EXPECT_EQ(w.FindByData(b)->frame, 4);
  EXPECT_EQ(*b, 1.0);
  EXPECT_EQ(w.problem().ParameterBlockTangentSize(a), 6);
  EXPECT_THAT(w.KeysOfFrame(4), ::testing::ElementsAre(Key{'p', 1, 4}));
  EXPECT_THAT(w.KeysOfModule(Module::kEstimation),
              ::testing::ElementsAre(Key{'x', 3, 0}));
}

TEST(Window, FactorsAreTaggedAndRemovedWithTheirBlocks) {
  Window w;
  const double zero = 0.0;
  w.AddBlock({'x', 0}, Module::kEstimation, 0, 1, &zero);
  w.AddBlock({'x', 1}, Module::kEstimation, 1, 1, &zero);
  w.AddBlock({'u', 1}, Module::kPlanning, 1, 1, &zero);
  const auto f0 = w.AddFactor(Module::kEstimation,
                              MakeDifference(1.0),
                              nullptr,
                              std::vector<Key>{{'x', 0}, {'x', 1}},
                              1);
  const auto f1 = w.AddFactor(Module::kPlanning,
                              MakeDirected(MakeDifference(2.0), {0}),
                              nullptr,
                              std::vector<Key>{{'x', 1}, {'u', 1}});
  ASSERT_NE(f0, nullptr);
  ASSERT_NE(f1, nullptr);
  EXPECT_FALSE(w.Factor(f0)->directed);
  EXPECT_EQ(w.Factor(f0)->frame, 1);
  EXPECT_TRUE(w.Factor(f1)->directed);
  EXPECT_EQ(w.Factor(f1)->owner, Module::kPlanning);
  EXPECT_EQ(w.FactorsOf({'x', 1}).size(), 2u);
  // An unknown key: nothing added.
  EXPECT_EQ(w.AddFactor(Module::kEstimation,
                        MakeDifference(0.0),
                        nullptr,
                        std::vector<Key>{{'x', 0}, {'x', 9}}),
            nullptr);
  EXPECT_EQ(w.NumFactors(), 2);
  ASSERT_TRUE(w.RemoveBlock({'x', 1}));
  EXPECT_EQ(w.NumFactors(), 0);
  EXPECT_EQ(w.problem().NumResidualBlocks(), 0);
  EXPECT_EQ(w.Factor(f0), nullptr);
}

TEST(Window, AddFactorFnAppliesThePolicy) {
  Window w;
  const double zero = 0.0;
  double* x = w.AddBlock({'x', 0}, Module::kEstimation, 0, 1, &zero);
  double* u = w.AddBlock({'u', 1}, Module::kPlanning, 1, 1, &zero);
  // Directed: blocks of another module than the owner are sources.
  AddFactorFn add =
      w.MakeAddFactorFn([](Module owner, const std::vector<Module>& modules) {
        std::vector<int> sources;
        for (size_t i = 0; i < modules.size(); ++i) {
          if (modules[i] != owner) sources.push_back(static_cast<int>(i));
        }
        return sources;
      });
  const auto id = add(Module::kPlanning, MakeDifference(3.0), nullptr, {x, u});
  ASSERT_NE(id, nullptr);
  EXPECT_TRUE(w.Factor(id)->directed);
  w.SetConstant({'x', 0});
  ceres::Solver::Options options;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &w.problem(), &summary);
  EXPECT_NEAR(*u, 3.0, 1e-6);
  EXPECT_EQ(*x, 0.0);
  w.RemoveModule(Module::kPlanning);
  EXPECT_FALSE(w.Has({'u', 1}));
  EXPECT_TRUE(w.FactorsOfModule(Module::kPlanning).empty());
}

}  // namespace
}  // namespace dynojepp

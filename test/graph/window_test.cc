#include "dynojepp/graph/window.h"

#include <algorithm>
#include <map>
#include <memory>
#include <random>
#include <vector>

#include "ceres/autodiff_cost_function.h"
#include "ceres/loss_function.h"
#include "ceres/sized_cost_function.h"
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

// r = x - c (1D).
struct Offset {
  explicit Offset(double c) : c(c) {}
  template <typename T>
  bool operator()(const T* x, T* r) const {
    r[0] = x[0] - T(c);
    return true;
  }
  double c;
};

// Window::ProgramOrder and SortByProgramOrder mirror Ceres' program order
// through additions and removals. Ceres shows its order only in
// Problem::Evaluate (all blocks, program order): block i at 0 with the
// factor x - c_i has gradient -c_i, and that factor residual -c_i, which
// names the block and the factor at each position.
TEST(Window, ProgramOrderIsCeres) {
  Window w;
  std::mt19937 rng(7);
  std::vector<Key> live;
  std::map<const double*, double> offset_of;
  std::map<ceres::ResidualBlockId, double> factor_offset;
  int next = 0;
  const auto add = [&](int count) {
    for (int n = 0; n < count; ++n, ++next) {
      const Key key{'x', next, 0};
      const double zero = 0.0;
      const double* data = w.AddBlock(key, Module::kEstimation, 0, 1, &zero);
      ASSERT_NE(data, nullptr);
      const double c = 1.0 + next;
      const ceres::ResidualBlockId id = w.AddFactor(
          Module::kEstimation,
          new ceres::AutoDiffCostFunction<Offset, 1, 1>(new Offset(c)),
          nullptr,
          std::vector<Key>{key});
      ASSERT_NE(id, nullptr);
      offset_of[data] = c;
      factor_offset[id] = c;
      live.push_back(key);
    }
  };
  const auto remove = [&](int count) {
    for (int n = 0; n < count && !live.empty(); ++n) {
      const size_t i =
          std::uniform_int_distribution<size_t>(0, live.size() - 1)(rng);
      offset_of.erase(w.Data(live[i]));
      for (ceres::ResidualBlockId id : w.FactorsOf(live[i]))
        factor_offset.erase(id);
      ASSERT_TRUE(w.RemoveBlock(live[i]));
      live.erase(live.begin() + static_cast<std::ptrdiff_t>(i));
    }
  };
  const auto check = [&](const char* phase) {
    double cost = 0.0;
    std::vector<double> residuals, gradient;
    ASSERT_TRUE(w.problem().Evaluate(ceres::Problem::EvaluateOptions(),
                                     &cost,
                                     &residuals,
                                     &gradient,
                                     nullptr));
    const std::vector<double*>& order = w.ProgramOrder();
    ASSERT_EQ(order.size(), gradient.size()) << phase;
    for (size_t p = 0; p < order.size(); ++p)
      EXPECT_EQ(offset_of.at(order[p]), -gradient[p]) << phase << " " << p;
    std::vector<ceres::ResidualBlockId> ids;
    for (const auto& [id, c] : factor_offset) ids.push_back(id);
    w.SortByProgramOrder(&ids);
    ASSERT_EQ(ids.size(), residuals.size()) << phase;
    for (size_t p = 0; p < ids.size(); ++p)
      EXPECT_EQ(factor_offset.at(ids[p]), -residuals[p]) << phase << " " << p;
  };
  add(12);
  check("added");
  remove(5);
  check("removed");
  add(7);
  remove(3);
  check("mixed");
  // Factors removed alone: the blocks stay, without a factor (gradient 0).
  for (int n = 0; n < 3; ++n) {
    const std::vector<ceres::ResidualBlockId> of = w.FactorsOf(live[2 * n]);
    ASSERT_EQ(of.size(), 1u);
    factor_offset.erase(of[0]);
    ASSERT_TRUE(w.RemoveFactor(of[0]));
    offset_of[w.Data(live[2 * n])] = 0.0;
  }
  check("factors removed");
  EXPECT_EQ(w.ProgramOrder().size(), live.size());
}

// A chain x0 - x1 - ... with odometry-like differences and a prior on x0,
// plus "plan" blocks p_i tied to x_last by a difference each and to each
// other: Window::SubProblem over the p_i solves as the whole window with
// every x held (the same reduced program: the same iterations, the same
// result bit for bit), and its cost is the window's minus the held factors'.
TEST(Window, SubProblemSolvesAsTheHeldWindow) {
  const auto build = [](Window* w, std::vector<Key>* plan) {
    std::mt19937 rng(3);
    std::normal_distribution<double> noise(0.0, 0.3);
    const double zero = 0.0;
    for (int i = 0; i < 40; ++i) {
      const double init = i + noise(rng);
      w->AddBlock(Key{'x', i, 0}, Module::kEstimation, i, 1, &init);
      if (i > 0) {
        w->AddFactor(Module::kEstimation,
                     MakeDifference(1.0 + 0.1 * noise(rng)),
                     new ceres::HuberLoss(0.5),
                     std::vector<Key>{Key{'x', i - 1, 0}, Key{'x', i, 0}});
      }
    }
    w->AddFactor(Module::kEstimation,
                 new ceres::AutoDiffCostFunction<Offset, 1, 1>(new Offset(0)),
                 nullptr,
                 std::vector<Key>{Key{'x', 0, 0}});
    // Removals, so that the program order is not the insertion order.
    for (int i : {3, 17, 29}) w->RemoveBlock(Key{'x', i, 0});
    for (int i = 0; i < 12; ++i) {
      const Key p{'p', i, 0};
      w->AddBlock(p, Module::kPlanning, 0, 1, &zero);
      plan->push_back(p);
      w->AddFactor(Module::kPlanning,
                   MakeDifference(0.5 * i + noise(rng)),
                   new ceres::CauchyLoss(1.0),
                   std::vector<Key>{Key{'x', 39, 0}, p});
      if (i > 0) {
        w->AddFactor(Module::kPlanning,
                     MakeDifference(0.5 + 0.1 * noise(rng)),
                     nullptr,
                     std::vector<Key>{Key{'p', i - 1, 0}, p});
      }
    }
    w->RemoveBlock(Key{'p', 4, 0});
    plan->erase(plan->begin() + 4);
  };
  Window held, own;
  std::vector<Key> plan_held, plan_own;
  build(&held, &plan_held);
  build(&own, &plan_own);
  for (const Key& key : held.Keys()) {
    if (key.symbol == 'x') held.SetConstant(key);
  }
  const std::unique_ptr<ceres::Problem> sub = own.SubProblem(plan_own);
  ASSERT_NE(sub, nullptr);
  EXPECT_EQ(sub->NumParameterBlocks(), static_cast<int>(plan_own.size()) + 1);
  EXPECT_EQ(sub->NumResidualBlocks(),
            static_cast<int>(own.FactorsOfModule(Module::kPlanning).size()));
  EXPECT_TRUE(sub->IsParameterBlockConstant(own.Data(Key{'x', 39, 0})));

  ceres::Solver::Options options;
  options.linear_solver_type = ceres::SPARSE_SCHUR;
  options.max_num_iterations = 50;
  ceres::Solver::Summary a, b;
  ceres::Solve(options, &held.problem(), &a);
  ceres::Solve(options, sub.get(), &b);
  ASSERT_TRUE(a.IsSolutionUsable()) << a.message;
  ASSERT_TRUE(b.IsSolutionUsable()) << b.message;
  EXPECT_EQ(a.iterations.size(), b.iterations.size());
  EXPECT_GT(a.iterations.size(), 2u);
  for (size_t i = 0; i < plan_held.size(); ++i)
    EXPECT_EQ(*held.Data(plan_held[i]), *own.Data(plan_own[i])) << i;
  EXPECT_GT(a.fixed_cost, 0.0);
  EXPECT_EQ(b.fixed_cost, 0.0);
  EXPECT_NEAR(
      a.final_cost - a.fixed_cost, b.final_cost, 1e-12 * (1.0 + a.final_cost));
  // The estimation blocks were not touched.
  for (const Key& key : own.Keys()) {
    if (key.symbol == 'x') {
      EXPECT_EQ(*own.Data(key), *held.Data(key));
    }
  }
}

// BuildStage without the fixed factors gathers the stage's factors from the
// variable blocks' residual sets instead of walking every factor: it lists
// what the walk (BuildStage with them) lists as the stage's factors, in the
// same program order with the same blocks, and StageResiduals names the
// same factors. The window's program order is not its insertion order
// (removals), and the stages include an unknown key, a repeated key and a
// factor touching two variable blocks.
TEST(Window, StageWithoutFixedFactorsListsWhatTheWalkLists) {
  Window w;
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.3);
  for (int i = 0; i < 30; ++i) {
    const double init = i + noise(rng);
    w.AddBlock(Key{'x', i, 0}, Module::kEstimation, i, 1, &init);
    if (i > 0) {
      w.AddFactor(Module::kEstimation,
                  MakeDifference(1.0),
                  i % 3 == 0 ? new ceres::HuberLoss(0.5) : nullptr,
                  std::vector<Key>{Key{'x', i - 1, 0}, Key{'x', i, 0}});
    }
    if (i % 4 == 0) {
      w.AddFactor(Module::kEstimation,
                  new ceres::AutoDiffCostFunction<Offset, 1, 1>(new Offset(i)),
                  nullptr,
                  std::vector<Key>{Key{'x', i, 0}});
    }
  }
  const double zero = 0.0;
  for (int i = 0; i < 10; ++i) {
    w.AddBlock(Key{'p', i, 0}, Module::kPlanning, 0, 1, &zero);
    w.AddFactor(Module::kPlanning,
                MakeDifference(0.5 * i),
                nullptr,
                std::vector<Key>{Key{'x', 20 + i % 5, 0}, Key{'p', i, 0}});
    if (i > 0) {
      w.AddFactor(Module::kPlanning,
                  MakeDifference(0.5),
                  new ceres::CauchyLoss(1.0),
                  std::vector<Key>{Key{'p', i - 1, 0}, Key{'p', i, 0}});
    }
  }
  for (int i : {2, 11, 23}) w.RemoveBlock(Key{'x', i, 0});
  w.RemoveBlock(Key{'p', 6, 0});

  std::vector<Key> plan;
  for (int i = 0; i < 10; ++i)
    if (i != 6) plan.push_back(Key{'p', i, 0});
  std::vector<Key> mixed = {Key{'p', 3, 0},
                            Key{'x', 21, 0},
                            Key{'x', 11, 0},  // removed: unknown
                            Key{'x', 7, 0},
                            Key{'p', 3, 0},  // repeated
                            Key{'x', 8, 0}};
  std::vector<Key> all;
  for (const BlockInfo* info : w.Blocks()) all.push_back(info->key);
  for (const std::vector<Key>* variable : {&plan, &mixed, &all}) {
    SCOPED_TRACE(variable->size());
    Window::Stage gathered, walked;
    w.BuildStage(*variable, &gathered, /*fixed=*/false);
    w.BuildStage(*variable, &walked, /*fixed=*/true);
    EXPECT_TRUE(gathered.fixed.empty());
    EXPECT_TRUE(gathered.fixed_data.empty());
    EXPECT_EQ(gathered.blocks, walked.blocks);
    EXPECT_EQ(gathered.variable, walked.variable);
    EXPECT_EQ(gathered.program_index, walked.program_index);
    EXPECT_EQ(gathered.block_indices, walked.block_indices);
    ASSERT_EQ(gathered.factors.size(), walked.factors.size());
    ASSERT_FALSE(gathered.factors.empty());
    std::vector<ceres::ResidualBlockId> ids;
    for (size_t f = 0; f < walked.factors.size(); ++f) {
      const Window::Stage::Factor& a = gathered.factors[f];
      const Window::Stage::Factor& b = walked.factors[f];
      EXPECT_EQ(a.id, b.id) << f;
      EXPECT_EQ(a.cost, b.cost) << f;
      EXPECT_EQ(a.loss, b.loss) << f;
      EXPECT_EQ(a.tangent, b.tangent) << f;
      EXPECT_EQ(a.first, b.first) << f;
      EXPECT_EQ(a.count, b.count) << f;
      ids.push_back(b.id);
    }
    EXPECT_EQ(w.StageResiduals(*variable), ids);
  }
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
  // Blocks(): every block's info, in Keys()' order.
  const std::vector<const BlockInfo*> infos = w.Blocks();
  ASSERT_EQ(infos.size(), 2u);
  const std::vector<Key> keys = w.Keys();
  for (size_t i = 0; i < infos.size(); ++i) {
    EXPECT_EQ(infos[i]->key, keys[i]);
    EXPECT_EQ(infos[i], w.Find(keys[i]));
  }
  EXPECT_EQ(infos[0]->data, b);  // 'p' < 'x'
  // The data lookup forgets a removed block, and still finds the other.
  ASSERT_TRUE(w.RemoveBlock({'p', 1, 4}));
  EXPECT_EQ(w.FindByData(b), nullptr);
  EXPECT_EQ(w.FindByData(a)->key, (Key{'x', 3, 0}));
  ASSERT_EQ(w.Blocks().size(), 1u);
  EXPECT_EQ(w.Blocks()[0]->data, a);
  // Kept between calls, and rebuilt after a block is added.
  EXPECT_EQ(&w.Blocks(), &w.Blocks());
  double c = 2.0;
  ASSERT_NE(w.AddExternalBlock({'a', 0}, Module::kPlanning, 0, 1, &c), nullptr);
  ASSERT_EQ(w.Blocks().size(), 2u);
  EXPECT_EQ(w.Blocks()[0]->data, &c);
  EXPECT_THAT(w.KeysOfModule(Module::kPlanning),
              ::testing::ElementsAre(Key{'a', 0, 0}));
}

// Through random additions and removals of the three modules' blocks (own
// and external storage), the key lookups (Has, Find, Data) and KeysOfModule
// agree with the key-ordered list of every block: each module's keys in
// key order, a removed key unknown.
TEST(Window, KeyLookupsAndModuleKeysFollowAdditionsAndRemovals) {
  Window w;
  std::mt19937 rng(11);
  std::vector<double> external(200, 0.5);
  std::vector<Key> live;
  const Module modules[] = {
      Module::kEstimation, Module::kPrediction, Module::kPlanning};
  const double init = 1.0;
  int next = 0;
  const auto check = [&](const char* what) {
    SCOPED_TRACE(what);
    const std::vector<Key> keys = w.Keys();
    ASSERT_EQ(keys.size(), live.size());
    for (const Module m : modules) {
      std::vector<Key> expected;
      for (const Key& key : keys) {
        ASSERT_TRUE(w.Has(key));
        ASSERT_NE(w.Find(key), nullptr);
        EXPECT_EQ(w.Find(key)->key, key);
        EXPECT_EQ(w.Data(key), w.Find(key)->data);
        if (w.Find(key)->module == m) expected.push_back(key);
      }
      EXPECT_EQ(w.KeysOfModule(m), expected) << ModuleName(m);
    }
  };
  for (int round = 0; round < 6; ++round) {
    for (int i = 0; i < 30; ++i, ++next) {
      const Module m = modules[rng() % 3];
      const Key key{static_cast<char>('a' + rng() % 3), next, round};
      const bool own = next % 4 != 0;
      double* data =
          own ? w.AddBlock(key, m, round, 1, &init)
              : w.AddExternalBlock(key, m, round, 1, &external[next % 200]);
      ASSERT_NE(data, nullptr);
      live.push_back(key);
    }
    check("added");
    std::shuffle(live.begin(), live.end(), rng);
    for (int i = 0; i < 12; ++i) {
      const Key gone = live.back();
      live.pop_back();
      ASSERT_TRUE(w.RemoveBlock(gone));
      EXPECT_FALSE(w.Has(gone));
      EXPECT_EQ(w.Find(gone), nullptr);
      EXPECT_EQ(w.Data(gone), nullptr);
    }
    check("removed");
  }
  w.RemoveModule(Module::kPlanning);
  live.erase(std::remove_if(live.begin(),
                            live.end(),
                            [&](const Key& key) { return !w.Has(key); }),
             live.end());
  check("planning removed");
  EXPECT_TRUE(w.KeysOfModule(Module::kPlanning).empty());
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

// FactorsOfModule: each module's factors in insertion order, after
// interleaved additions and removals (by factor and with a block); checked
// against a brute-force filter of all factors sorted by sequence.
TEST(Window, FactorsOfModuleInInsertionOrder) {
  Window w;
  const double zero = 0.0;
  for (int i = 0; i < 6; ++i)
    w.AddBlock({'x', i}, Module::kEstimation, i, 1, &zero);
  const Module owners[] = {
      Module::kPlanning, Module::kEstimation, Module::kPrediction};
  std::vector<ceres::ResidualBlockId> all;
  for (int i = 0; i < 30; ++i) {
    all.push_back(
        w.AddFactor(owners[(i * 7) % 3],
                    MakeDifference(i),
                    nullptr,
                    std::vector<Key>{{'x', i % 6}, {'x', (i + 1) % 6}}));
  }
  EXPECT_TRUE(w.RemoveFactor(all[4]));
  EXPECT_TRUE(w.RemoveFactor(all[17]));
  ASSERT_TRUE(w.RemoveBlock({'x', 2}));  // factors 1, 2, 7, 8, 13, ...
  for (const Module m : owners) {
    std::vector<ceres::ResidualBlockId> expected;
    for (ceres::ResidualBlockId id : all) {
      const FactorInfo* f = w.Factor(id);
      if (f != nullptr && f->owner == m) expected.push_back(id);
    }
    EXPECT_FALSE(expected.empty());
    EXPECT_EQ(w.FactorsOfModule(m), expected) << ModuleName(m);
  }
  w.RemoveModule(Module::kPrediction);
  EXPECT_TRUE(w.FactorsOfModule(Module::kPrediction).empty());
  int left = 0;
  for (const Module m : owners) left += w.FactorsOfModule(m).size();
  EXPECT_EQ(left, w.NumFactors());
}

// DirectedFactors: the residual blocks of the problem whose cost is a
// DirectedCostFunction, in Ceres' own program order
// (Problem::GetResidualBlocks lists the program's residual blocks in order),
// through interleaved additions and removals of factors, blocks and a module.
TEST(Window, DirectedFactorsAreTheProblemsInProgramOrder) {
  Window w;
  const double zero = 0.0;
  for (int i = 0; i < 8; ++i) {
    w.AddBlock({'x', i},
               i < 5 ? Module::kEstimation : Module::kPrediction,
               i,
               1,
               &zero);
  }
  std::vector<ceres::ResidualBlockId> all;
  for (int i = 0; i < 40; ++i) {
    ceres::CostFunction* cost = MakeDifference(i);
    if (i % 3 != 1) cost = MakeDirected(cost, {0});
    all.push_back(
        w.AddFactor(i % 4 == 0 ? Module::kPrediction : Module::kEstimation,
                    cost,
                    nullptr,
                    std::vector<Key>{{'x', i % 8}, {'x', (i + 3) % 8}}));
    ASSERT_NE(all.back(), nullptr);
  }
  const auto expected = [&w] {
    std::vector<ceres::ResidualBlockId> ids, directed;
    w.problem().GetResidualBlocks(&ids);
    for (ceres::ResidualBlockId id : ids) {
      const ceres::CostFunction* cost =
          w.problem().GetCostFunctionForResidualBlock(id);
      if (dynamic_cast<const DirectedCostFunction*>(cost) != nullptr)
        directed.push_back(id);
    }
    return directed;
  };
  EXPECT_EQ(w.DirectedFactors().size(), 27u);
  EXPECT_EQ(w.DirectedFactors(), expected()) << "added";
  for (const int i : {0, 5, 13, 14, 30}) ASSERT_TRUE(w.RemoveFactor(all[i]));
  EXPECT_EQ(w.DirectedFactors(), expected()) << "factors removed";
  ASSERT_TRUE(w.RemoveBlock({'x', 2}));
  EXPECT_EQ(w.DirectedFactors(), expected()) << "block removed";
  for (int i = 0; i < 6; ++i) {
    w.AddFactor(Module::kEstimation,
                MakeDirected(MakeDifference(-i), {1}),
                nullptr,
                std::vector<Key>{{'x', 3}, {'x', i % 2 == 0 ? 1 : 4}});
  }
  w.RemoveModule(Module::kPrediction);
  const std::vector<ceres::ResidualBlockId> left = w.DirectedFactors();
  EXPECT_FALSE(left.empty());
  EXPECT_EQ(left, expected()) << "module removed";
  for (ceres::ResidualBlockId id : left) {
    EXPECT_TRUE(w.Factor(id)->directed);
    EXPECT_EQ(w.Factor(id)->owner, Module::kEstimation);
  }
}

// FactorsOfAny: the factors touching any of the keys, each once, in
// insertion order (not the problem's address order), unknown keys skipped;
// the reference is a pass over the factors in the order they were added.
TEST(Window, FactorsOfAnyInInsertionOrderOnce) {
  Window w;
  const double zero = 0.0;
  for (int i = 0; i < 8; ++i)
    w.AddBlock({'x', i}, Module::kEstimation, i, 1, &zero);
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> pick(0, 7);
  std::vector<ceres::ResidualBlockId> all;
  for (int i = 0; i < 60; ++i) {
    const int a = pick(rng);
    int b = pick(rng);
    if (b == a) b = (a + 1) % 8;
    all.push_back(w.AddFactor(Module::kEstimation,
                              MakeDifference(i),
                              nullptr,
                              std::vector<Key>{{'x', a}, {'x', b}}));
  }
  for (int i = 0; i < 60; i += 7) ASSERT_TRUE(w.RemoveFactor(all[i]));
  const std::vector<Key> keys = {{'x', 5}, {'q', 1}, {'x', 1}, {'x', 5}};
  std::vector<ceres::ResidualBlockId> expected;
  for (ceres::ResidualBlockId id : all) {
    const FactorInfo* f = w.Factor(id);
    if (f == nullptr) continue;
    for (const Key& k : f->keys) {
      if (k == Key{'x', 5} || k == Key{'x', 1}) {
        expected.push_back(id);
        break;
      }
    }
  }
  ASSERT_GT(expected.size(), 10u);
  EXPECT_EQ(w.FactorsOfAny(keys), expected);
  EXPECT_TRUE(w.FactorsOfAny({{'q', 1}}).empty());
}

TEST(Window, ExternalBlocksStayOwnedByTheCaller) {
  Window w;
  double storage[2] = {1.0, 2.0};
  double* x = w.AddExternalBlock({'p', 1}, Module::kPlanning, 1, 2, storage);
  ASSERT_EQ(x, storage);
  EXPECT_EQ(w.AddExternalBlock({'p', 2}, Module::kPlanning, 1, 2, storage),
            nullptr);  // the same storage twice
  EXPECT_EQ(w.FindByData(storage)->key, (Key{'p', 1}));
  EXPECT_EQ(w.Find({'p', 1})->module, Module::kPlanning);
  w.RemoveModule(Module::kPlanning);
  EXPECT_FALSE(w.Has({'p', 1}));
  EXPECT_EQ(w.problem().NumParameterBlocks(), 0);
  EXPECT_EQ(storage[1], 2.0);
}

// Overlapping storage is refused as the same storage is (Ceres would abort
// on the alias), whichever block came first and whichever is external.
TEST(Window, OverlappingExternalStorageIsRefused) {
  Window w;
  double storage[4] = {1.0, 2.0, 3.0, 4.0};
  ASSERT_EQ(w.AddExternalBlock({'p', 1}, Module::kPlanning, 1, 2, storage + 1),
            storage + 1);
  EXPECT_EQ(w.AddExternalBlock({'p', 2}, Module::kPlanning, 1, 2, storage),
            nullptr);  // its second entry is the first block's first
  EXPECT_EQ(w.AddExternalBlock({'p', 3}, Module::kPlanning, 1, 1, storage + 2),
            nullptr);  // inside the first block
  EXPECT_EQ(w.AddExternalBlock({'p', 4}, Module::kPlanning, 1, 1, storage),
            storage);  // adjacent, not overlapping
  EXPECT_EQ(w.AddExternalBlock({'p', 5}, Module::kPlanning, 1, 1, storage + 3),
            storage + 3);
  const double init[3] = {0.0, 0.0, 0.0};
  double* owned = w.AddBlock({'x', 1}, Module::kEstimation, 1, 3, init);
  ASSERT_NE(owned, nullptr);
  EXPECT_EQ(w.AddExternalBlock({'p', 6}, Module::kPlanning, 1, 1, owned + 2),
            nullptr);  // inside a block the window owns
  EXPECT_EQ(w.AddExternalBlock({'p', 7}, Module::kPlanning, 1, 2, owned - 1),
            nullptr);  // over the start of one
  EXPECT_EQ(w.problem().NumParameterBlocks(), 4);
  EXPECT_FALSE(w.Has({'p', 2}));
  EXPECT_FALSE(w.Has({'p', 3}));
  EXPECT_FALSE(w.Has({'p', 6}));
  EXPECT_FALSE(w.Has({'p', 7}));
  // Once a block leaves, its storage may be used again.
  w.RemoveModule(Module::kPlanning);
  EXPECT_EQ(w.AddExternalBlock({'p', 2}, Module::kPlanning, 1, 2, storage),
            storage);
}

// The window owns its factors' costs and losses: each is deleted exactly
// once, when its factor is removed (alone, with a block or with a module)
// or with the window, and a rejected factor's at once.
int live_costs = 0;
int live_losses = 0;
struct CountedCost final : ceres::SizedCostFunction<1, 1, 1> {
  CountedCost() { ++live_costs; }
  ~CountedCost() override { --live_costs; }
  bool Evaluate(double const* const* x, double* r, double** j) const override {
    r[0] = x[1][0] - x[0][0];
    if (j != nullptr) {
      if (j[0] != nullptr) j[0][0] = -1.0;
      if (j[1] != nullptr) j[1][0] = 1.0;
    }
    return true;
  }
};
struct CountedLoss final : ceres::LossFunction {
  CountedLoss() { ++live_losses; }
  ~CountedLoss() override { --live_losses; }
  void Evaluate(double s, double rho[3]) const override {
    rho[0] = s;
    rho[1] = 1.0;
    rho[2] = 0.0;
  }
};

TEST(Window, OwnsTheCostsAndLossesOfItsFactors) {
  live_costs = live_losses = 0;
  {
    Window w;
    const double zero = 0.0;
    w.AddBlock({'x', 0}, Module::kEstimation, 0, 1, &zero);
    w.AddBlock({'x', 1}, Module::kEstimation, 1, 1, &zero);
    w.AddBlock({'x', 2}, Module::kEstimation, 2, 1, &zero);
    w.AddBlock({'u', 0}, Module::kPlanning, 0, 1, &zero);
    w.AddBlock({'u', 1}, Module::kPlanning, 1, 1, &zero);
    const auto f01 = w.AddFactor(Module::kEstimation,
                                 new CountedCost,
                                 new CountedLoss,
                                 std::vector<Key>{{'x', 0}, {'x', 1}});
    w.AddFactor(Module::kEstimation,
                new CountedCost,
                new CountedLoss,
                std::vector<Key>{{'x', 1}, {'x', 2}});
    w.AddFactor(Module::kEstimation,
                new CountedCost,
                nullptr,
                std::vector<Key>{{'x', 0}, {'x', 2}});
    w.AddFactor(Module::kPlanning,
                new CountedCost,
                new CountedLoss,
                std::vector<Key>{{'u', 0}, {'u', 1}});
    w.AddFactor(Module::kPlanning,
                new CountedCost,
                new CountedLoss,
                std::vector<Key>{{'x', 2}, {'u', 0}});
    EXPECT_EQ(live_costs, 5);
    EXPECT_EQ(live_losses, 4);
    // Rejected (unknown key): deleted at once.
    EXPECT_EQ(w.AddFactor(Module::kEstimation,
                          new CountedCost,
                          new CountedLoss,
                          std::vector<Key>{{'x', 0}, {'x', 9}}),
              nullptr);
    EXPECT_EQ(live_costs, 5);
    EXPECT_EQ(live_losses, 4);
    ASSERT_TRUE(w.RemoveFactor(f01));
    EXPECT_EQ(live_costs, 4);
    EXPECT_EQ(live_losses, 3);
    // x_0 takes the factor (x_0, x_2) with it.
    ASSERT_TRUE(w.RemoveBlock({'x', 0}));
    EXPECT_EQ(live_costs, 3);
    EXPECT_EQ(live_losses, 3);
    // Both planning factors.
    w.RemoveModule(Module::kPlanning);
    EXPECT_EQ(live_costs, 1);
    EXPECT_EQ(live_losses, 1);
    EXPECT_EQ(w.NumFactors(), 1);
    EXPECT_EQ(w.problem().NumResidualBlocks(), 1);
  }
  EXPECT_EQ(live_costs, 0);
  EXPECT_EQ(live_losses, 0);
}

// FactorsOfModule stays the live factors of a module in insertion order
// through many removals (the list is compacted lazily) and additions that
// may reuse removed factors' addresses; against a list kept here.
TEST(Window, FactorsOfModuleThroughManyRemovals) {
  Window w;
  const double zero = 0.0;
  for (int k = 0; k < 4; ++k) {
    w.AddBlock({'x', k}, Module::kEstimation, k, 1, &zero);
    w.AddBlock({'u', k}, Module::kPlanning, k, 1, &zero);
  }
  std::vector<ceres::ResidualBlockId> expected[2];  // estimation, planning
  std::mt19937 rng(4);
  for (int round = 0; round < 6; ++round) {
    for (int i = 0; i < 150; ++i) {
      const bool planning = (i + round) % 3 == 0;
      const char s = planning ? 'u' : 'x';
      const auto id =
          w.AddFactor(planning ? Module::kPlanning : Module::kEstimation,
                      MakeDifference(1.0),
                      nullptr,
                      std::vector<Key>{{s, i % 4}, {s, (i + 1) % 4}});
      ASSERT_NE(id, nullptr);
      expected[planning ? 1 : 0].push_back(id);
    }
    // Remove about two thirds of each list, in a random order.
    for (auto& list : expected) {
      std::vector<ceres::ResidualBlockId> order = list;
      std::shuffle(order.begin(), order.end(), rng);
      order.resize(order.size() * 2 / 3);
      for (ceres::ResidualBlockId id : order) {
        ASSERT_TRUE(w.RemoveFactor(id));
        list.erase(std::find(list.begin(), list.end(), id));
      }
    }
    EXPECT_EQ(w.FactorsOfModule(Module::kEstimation), expected[0]);
    EXPECT_EQ(w.FactorsOfModule(Module::kPlanning), expected[1]);
    EXPECT_TRUE(w.FactorsOfModule(Module::kPrediction).empty());
  }
  w.RemoveModule(Module::kPlanning);
  EXPECT_TRUE(w.FactorsOfModule(Module::kPlanning).empty());
  EXPECT_EQ(w.FactorsOfModule(Module::kEstimation), expected[0]);
  EXPECT_EQ(w.NumFactors(), static_cast<int>(expected[0].size()));
}

}  // namespace
}  // namespace dynojepp

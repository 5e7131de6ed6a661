// Small factor graphs with an estimation part and a downstream (prediction or
// planning) part, built into a ceres::Problem under one information flow.
// Used by the paper's toy example (toy_example.h) and by the solver-policy
// measurements (policy_problems.h); the graph is fixed and only the flow
// changes, which is the paper's fairness rule (DESIGN.md §2).
//
// A factor owned by module M, under Flow::kDirected, is directed with the
// blocks of other modules as its sources (the flow policy of graph/module.h).
#ifndef DYNOJEPP_TOY_TOY_GRAPH_H_
#define DYNOJEPP_TOY_TOY_GRAPH_H_

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "ceres/problem.h"
#include "ceres/solver.h"
#include "dynojepp/graph/directed_solver.h"
#include "dynojepp/graph/module.h"

namespace dynojepp {

enum class Flow {
  kEstimationOnly,           // estimation factors only
  kDownstreamGivenEstimate,  // downstream factors; estimation blocks constant
  kUndirected,               // every factor, ordinary
  kDirected,                 // every factor, cross-module ones directed
};

const char* FlowName(Flow flow);

struct ToyBlock {
  std::string name;
  Module module;
  std::vector<double> initial;
  bool se3 = false;  // a pose block [t, q] with SE3Manifold
};

struct ToyFactor {
  std::string name;
  Module owner;
  std::function<ceres::CostFunction*()> make;
  std::vector<int> blocks;  // indices into ToyGraph::blocks()
};

using BlockValues = std::vector<std::vector<double>>;

class ToyGraph {
 public:
  explicit ToyGraph(std::string name) : name_(std::move(name)) {}

  int AddBlock(std::string name,
               Module module,
               std::vector<double> initial,
               bool se3 = false);
  void AddFactor(std::string name,
                 Module owner,
                 std::function<ceres::CostFunction*()> make,
                 std::vector<int> blocks);

  const std::string& name() const { return name_; }
  const std::vector<ToyBlock>& blocks() const { return blocks_; }
  const std::vector<ToyFactor>& factors() const { return factors_; }
  BlockValues InitialValues() const;
  std::vector<int> BlocksOf(Module module) const;
  std::vector<int> DownstreamBlocks() const;  // every non-estimation block

  // Whether `factor` takes part in a problem built under `flow`.
  static bool Includes(const ToyFactor& factor, Flow flow);

 private:
  std::string name_;
  std::vector<ToyBlock> blocks_;
  std::vector<ToyFactor> factors_;
};

// One problem built from a graph under a flow (`graph` must outlive it),
// owning the parameter values
// (starting from `start`, or the graph's initial values) and, for kDirected,
// the DirectedSolver that must outlive the problem.
class ToyInstance {
 public:
  ToyInstance(const ToyGraph& graph,
              Flow flow,
              DirectedPolicy policy = kDefaultDirectedPolicy,
              const BlockValues* start = nullptr);

  ceres::Problem& problem() { return *problem_; }
  const ToyGraph& graph() const { return graph_; }
  Flow flow() const { return flow_; }
  double* block(int i) { return values_[i].data(); }
  const BlockValues& values() const { return values_; }
  bool InProblem(int block) const { return in_problem_[block]; }
  // The residual block of graph factor i, nullptr if not part of this flow.
  ceres::ResidualBlockId residual_block(int factor) const {
    return residual_blocks_[factor];
  }

  SolveReport Solve(const ceres::Solver::Options& options);

 private:
  const ToyGraph& graph_;
  Flow flow_;
  std::unique_ptr<DirectedSolver> solver_;  // declared first: outlives problem_
  BlockValues values_;
  std::vector<bool> in_problem_;
  std::vector<ceres::ResidualBlockId> residual_blocks_;
  std::unique_ptr<ceres::Problem> problem_;
};

// Options for reference solves: function/gradient/parameter tolerances
// 1e-15/1e-14/1e-14 and up to `max_iterations` iterations.
ceres::Solver::Options TightSolverOptions(int max_iterations = 500);

// The sequential solve, the fixed point of a directed solve: the estimation
// blocks at the estimation-only optimum, then the downstream blocks optimal
// with the estimate held constant (both with TightSolverOptions, starting from
// the graph's initial values). Returns false if either solve fails.
bool SolveSequential(const ToyGraph& graph, BlockValues* values);

// Max over the estimation blocks of the difference to `reference`: the norm of
// Log(ref^{-1} est) for SE(3) blocks, the max abs difference otherwise.
double EstimationError(const ToyGraph& graph,
                       const BlockValues& values,
                       const BlockValues& reference);
double DownstreamError(const ToyGraph& graph,
                       const BlockValues& values,
                       const BlockValues& reference);

// Max abs component of the gradient of the downstream cost (every
// non-estimation factor) w.r.t. the downstream blocks at `values`, with the
// estimation blocks held fixed: first-order optimality given the estimate.
double DownstreamGradient(const ToyGraph& graph, const BlockValues& values);

}  // namespace dynojepp

#endif  // DYNOJEPP_TOY_TOY_GRAPH_H_

#include "dynojepp/toy/toy_graph.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "dynojepp/geometry/se3.h"
#include "dynojepp/geometry/se3_manifold.h"

namespace dynojepp {

const char* FlowName(Flow flow) {
  switch (flow) {
    case Flow::kEstimationOnly:
      return "estimation_only";
    case Flow::kDownstreamGivenEstimate:
      return "downstream_given_estimate";
    case Flow::kUndirected:
      return "undirected";
    case Flow::kDirected:
      return "directed";
  }
  return "unknown";
}

int ToyGraph::AddBlock(std::string name,
                       Module module,
                       std::vector<double> initial,
                       bool se3) {
  blocks_.push_back(ToyBlock{std::move(name), module, std::move(initial), se3});
  return static_cast<int>(blocks_.size()) - 1;
}

void ToyGraph::AddFactor(std::string name,
                         Module owner,
                         std::function<ceres::CostFunction*()> make,
                         std::vector<int> blocks) {
  factors_.push_back(
      ToyFactor{std::move(name), owner, std::move(make), std::move(blocks)});
}

BlockValues ToyGraph::InitialValues() const {
  BlockValues values;
  for (const ToyBlock& b : blocks_) values.push_back(b.initial);
  return values;
}

std::vector<int> ToyGraph::BlocksOf(Module module) const {
  std::vector<int> ids;
  for (size_t i = 0; i < blocks_.size(); ++i) {
    if (blocks_[i].module == module) ids.push_back(static_cast<int>(i));
  }
  return ids;
}

std::vector<int> ToyGraph::DownstreamBlocks() const {
  std::vector<int> ids;
  for (size_t i = 0; i < blocks_.size(); ++i) {
    if (blocks_[i].module != Module::kEstimation) {
      ids.push_back(static_cast<int>(i));
    }
  }
  return ids;
}

bool ToyGraph::Includes(const ToyFactor& factor, Flow flow) {
  switch (flow) {
    case Flow::kEstimationOnly:
      return factor.owner == Module::kEstimation;
    case Flow::kDownstreamGivenEstimate:
      return factor.owner != Module::kEstimation;
    case Flow::kUndirected:
    case Flow::kDirected:
      return true;
  }
  return false;
}

ToyInstance::ToyInstance(const ToyGraph& graph,
                         Flow flow,
                         DirectedPolicy policy,
                         const BlockValues* start)
    : graph_(graph),
      flow_(flow),
      solver_(std::make_unique<DirectedSolver>(policy)),
      values_(start != nullptr ? *start : graph.InitialValues()),
      in_problem_(graph.blocks().size(), false),
      residual_blocks_(graph.factors().size(), nullptr) {
  ceres::Problem::Options options;
  options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_ = std::make_unique<ceres::Problem>(solver_->ProblemOptions(options));
  const auto& blocks = graph.blocks();
  for (size_t f = 0; f < graph.factors().size(); ++f) {
    const ToyFactor& factor = graph.factors()[f];
    if (!ToyGraph::Includes(factor, flow)) continue;
    std::vector<double*> pointers;
    std::vector<int> sources;
    for (size_t k = 0; k < factor.blocks.size(); ++k) {
      const int b = factor.blocks[k];
      pointers.push_back(values_[b].data());
      if (!in_problem_[b]) {
        in_problem_[b] = true;
        problem_->AddParameterBlock(
            values_[b].data(),
            static_cast<int>(values_[b].size()),
            blocks[b].se3 ? SharedSE3Manifold() : nullptr);
      }
      if (blocks[b].module != factor.owner)
        sources.push_back(static_cast<int>(k));
    }
    ceres::CostFunction* cost = factor.make();
    if (flow == Flow::kDirected && !sources.empty()) {
      cost = solver_->MakeDirected(cost, sources);
    }
    residual_blocks_[f] = problem_->AddResidualBlock(cost, nullptr, pointers);
  }
  if (flow == Flow::kDownstreamGivenEstimate) {
    for (size_t b = 0; b < blocks.size(); ++b) {
      if (in_problem_[b] && blocks[b].module == Module::kEstimation) {
        problem_->SetParameterBlockConstant(values_[b].data());
      }
    }
  }
}

SolveReport ToyInstance::Solve(const ceres::Solver::Options& options) {
  return solver_->Solve(options, problem_.get());
}

ceres::Solver::Options TightSolverOptions(int max_iterations) {
  ceres::Solver::Options options;
  options.function_tolerance = 1e-15;
  options.gradient_tolerance = 1e-14;
  options.parameter_tolerance = 1e-14;
  options.max_num_iterations = max_iterations;
  options.linear_solver_type = ceres::DENSE_QR;
  return options;
}

bool SolveSequential(const ToyGraph& graph, BlockValues* values) {
  ToyInstance estimation(
      graph, Flow::kEstimationOnly, DirectedPolicy::kPlainLM);
  if (!estimation.Solve(TightSolverOptions()).usable()) return false;
  BlockValues start = graph.InitialValues();
  for (int b : graph.BlocksOf(Module::kEstimation)) {
    start[b] = estimation.values()[b];
  }
  ToyInstance downstream(
      graph, Flow::kDownstreamGivenEstimate, DirectedPolicy::kPlainLM, &start);
  if (!downstream.Solve(TightSolverOptions()).usable()) return false;
  *values = downstream.values();
  return true;
}

namespace {

double BlockError(const ToyBlock& block,
                  const std::vector<double>& value,
                  const std::vector<double>& reference) {
  if (block.se3) {
    const SE3d a = SE3d::FromArray(value.data());
    const SE3d b = SE3d::FromArray(reference.data());
    return (b.inverse() * a).Log().norm();
  }
  double error = 0.0;
  for (size_t i = 0; i < value.size(); ++i) {
    error = std::max(error, std::abs(value[i] - reference[i]));
  }
  return error;
}

double MaxError(const ToyGraph& graph,
                const std::vector<int>& ids,
                const BlockValues& values,
                const BlockValues& reference) {
  double error = 0.0;
  for (int b : ids) {
    error =
        std::max(error, BlockError(graph.blocks()[b], values[b], reference[b]));
  }
  return error;
}

}  // namespace

double EstimationError(const ToyGraph& graph,
                       const BlockValues& values,
                       const BlockValues& reference) {
  return MaxError(
      graph, graph.BlocksOf(Module::kEstimation), values, reference);
}

double DownstreamError(const ToyGraph& graph,
                       const BlockValues& values,
                       const BlockValues& reference) {
  return MaxError(graph, graph.DownstreamBlocks(), values, reference);
}

double DownstreamGradient(const ToyGraph& graph, const BlockValues& values) {
  ToyInstance instance(
      graph, Flow::kDownstreamGivenEstimate, DirectedPolicy::kPlainLM, &values);
  double cost = 0.0;
  std::vector<double> gradient;
  ceres::Problem::EvaluateOptions options;
  if (!instance.problem().Evaluate(
          options, &cost, nullptr, &gradient, nullptr)) {
    return HUGE_VAL;
  }
  double max_abs = 0.0;
  for (double g : gradient) max_abs = std::max(max_abs, std::abs(g));
  return max_abs;
}

}  // namespace dynojepp

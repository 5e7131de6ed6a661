#include "dynojepp/graph/directed_cost_function.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <utility>

#include "dynojepp/graph/source_snapshot.h"

namespace dynojepp {

DirectedCostFunction::DirectedCostFunction(ceres::CostFunction* inner,
                                           std::vector<int> source_blocks,
                                           ceres::Ownership ownership)
    : inner_(inner),
      ownership_(ownership),
      source_blocks_(std::move(source_blocks)) {
  if (inner_ == nullptr) {
    std::fprintf(stderr, "DirectedCostFunction: inner cost is null\n");
    std::abort();
  }
  const int num_blocks =
      static_cast<int>(inner_->parameter_block_sizes().size());
  is_source_.assign(num_blocks, false);
  for (int block : source_blocks_) {
    if (block < 0 || block >= num_blocks || is_source_[block]) {
      std::fprintf(stderr,
                   "DirectedCostFunction: source block %d is invalid or "
                   "repeated (the cost has %d parameter blocks)\n",
                   block,
                   num_blocks);
      std::abort();
    }
    is_source_[block] = true;
  }
  *mutable_parameter_block_sizes() = inner_->parameter_block_sizes();
  set_num_residuals(inner_->num_residuals());
}

DirectedCostFunction::~DirectedCostFunction() {
  if (ownership_ == ceres::TAKE_OWNERSHIP) delete inner_;
}

bool DirectedCostFunction::Evaluate(double const* const* parameters,
                                    double* residuals,
                                    double** jacobians) const {
  const int num_blocks = static_cast<int>(is_source_.size());
  // At most a handful of blocks per factor; avoid a heap allocation per call.
  constexpr int kMaxInline = 16;
  if (snapshot_ != nullptr && snapshot_->engaged()) {
    const std::vector<const double*>* frozen = snapshot_->FrozenSources(this);
    // Not collected by Engage(): the factor was added after it, or the
    // snapshot was engaged on another problem. Fail the evaluation loudly
    // rather than mix frozen and live sources.
    if (frozen == nullptr) return false;
    const double* inline_params[kMaxInline];
    std::vector<const double*> heap_params;
    const double** params = inline_params;
    if (num_blocks > kMaxInline) {
      heap_params.resize(num_blocks);
      params = heap_params.data();
    }
    for (int i = 0; i < num_blocks; ++i) {
      params[i] = is_source_[i] ? (*frozen)[i] : parameters[i];
    }
    return EvaluateAt(params, residuals, jacobians);
  }
  return EvaluateAt(parameters, residuals, jacobians);
}

bool DirectedCostFunction::EvaluateAt(double const* const* parameters,
                                      double* residuals,
                                      double** jacobians) const {
  if (jacobians == nullptr) {
    return inner_->Evaluate(parameters, residuals, nullptr);
  }
  const int num_blocks = static_cast<int>(is_source_.size());
  constexpr int kMaxInline = 16;
  double* inline_jacobians[kMaxInline];
  std::vector<double*> heap_jacobians;
  double** inner_jacobians = inline_jacobians;
  if (num_blocks > kMaxInline) {
    heap_jacobians.resize(num_blocks);
    inner_jacobians = heap_jacobians.data();
  }
  for (int i = 0; i < num_blocks; ++i) {
    inner_jacobians[i] = is_source_[i] ? nullptr : jacobians[i];
  }
  if (!inner_->Evaluate(parameters, residuals, inner_jacobians)) return false;
  const int num_residuals = inner_->num_residuals();
  for (int block : source_blocks_) {
    if (jacobians[block] != nullptr) {
      std::fill_n(jacobians[block],
                  num_residuals * parameter_block_sizes()[block],
                  0.0);
    }
  }
  return true;
}

ceres::CostFunction* MakeDirected(ceres::CostFunction* inner,
                                  std::vector<int> source_blocks) {
  return new DirectedCostFunction(inner, std::move(source_blocks));
}

ceres::CostFunction* MakeDirected(ceres::CostFunction* inner,
                                  std::vector<int> source_blocks,
                                  const SourceSnapshot* snapshot) {
  auto* directed = new DirectedCostFunction(inner, std::move(source_blocks));
  directed->set_snapshot(snapshot);
  return directed;
}

}  // namespace dynojepp

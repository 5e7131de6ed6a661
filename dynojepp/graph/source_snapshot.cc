#include "dynojepp/graph/source_snapshot.h"

#include <algorithm>
#include <cmath>

#include "dynojepp/graph/directed_cost_function.h"

namespace dynojepp {

bool SourceSnapshot::Engage(const ceres::Problem& problem, std::string* error) {
  Disengage();
  std::vector<ceres::ResidualBlockId> residual_blocks;
  problem.GetResidualBlocks(&residual_blocks);
  std::vector<double*> blocks;
  for (ceres::ResidualBlockId id : residual_blocks) {
    const auto* directed = dynamic_cast<const DirectedCostFunction*>(
        problem.GetCostFunctionForResidualBlock(id));
    if (directed == nullptr || directed->snapshot() != this) continue;
    problem.GetParameterBlocksForResidualBlock(id, &blocks);
    std::vector<const double*> frozen(blocks.size(), nullptr);
    for (int source : directed->source_blocks()) {
      const double* live = blocks[source];
      auto it = frozen_.find(live);
      if (it == frozen_.end()) {
        it = frozen_
                 .emplace(live,
                          std::vector<double>(problem.ParameterBlockSize(live)))
                 .first;
      }
      frozen[source] = it->second.data();
    }
    const auto [entry, inserted] = by_factor_.emplace(directed, frozen);
    if (!inserted && entry->second != frozen) {
      if (error != nullptr) {
        *error =
            "a directed cost function object bound to the snapshot is "
            "shared by residual blocks with different source blocks";
      }
      Disengage();
      return false;
    }
  }
  TakeSnapshot();
  engaged_ = true;
  return true;
}

void SourceSnapshot::Disengage() {
  engaged_ = false;
  frozen_.clear();
  by_factor_.clear();
}

void SourceSnapshot::PrepareForEvaluation(bool evaluate_jacobians,
                                          bool new_evaluation_point) {
  ++num_callbacks_;
  // A Jacobian evaluation happens exactly at a linearisation point: the
  // current iterate of the trust-region method (or a Problem::Evaluate /
  // covariance call, where the snapshot then equals the live values). Ceres
  // has copied the evaluation point into the user's blocks by now.
  if (evaluate_jacobians && engaged_ && refresh_at_linearisation_) {
    TakeSnapshot();
  }
}

double SourceSnapshot::Refreeze() {
  if (!engaged_) return 0.0;
  const double change = MaxDisplacement();
  TakeSnapshot();
  return change;
}

double SourceSnapshot::MaxDisplacement() const {
  double change = 0.0;
  for (const auto& [live, values] : frozen_) {
    for (size_t i = 0; i < values.size(); ++i) {
      change = std::max(change, std::abs(live[i] - values[i]));
    }
  }
  return change;
}

void SourceSnapshot::CopyLive(std::vector<double>* out) const {
  out->clear();
  for (const auto& [live, values] : frozen_) {
    out->insert(out->end(), live, live + values.size());
  }
}

double SourceSnapshot::MaxAbsSource() const {
  double m = 0.0;
  for (const auto& entry : frozen_) {
    for (double v : entry.second) m = std::max(m, std::abs(v));
  }
  return m;
}

void SourceSnapshot::TakeSnapshot() {
  for (auto& [live, values] : frozen_) {
    std::copy(live, live + values.size(), values.begin());
  }
  ++num_snapshots_;
}

const std::vector<const double*>* SourceSnapshot::FrozenSources(
    const DirectedCostFunction* factor) const {
  if (!engaged_) return nullptr;
  const auto it = by_factor_.find(factor);
  return it == by_factor_.end() ? nullptr : &it->second;
}

}  // namespace dynojepp

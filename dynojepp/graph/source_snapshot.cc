#include "dynojepp/graph/source_snapshot.h"

#include <algorithm>
#include <cmath>
#include <type_traits>
#include <typeinfo>
#include <utility>
#include <vector>

#include "dynojepp/graph/directed_cost_function.h"

namespace dynojepp {

// Engage() tests the exact type instead of a dynamic_cast.
static_assert(std::is_final_v<DirectedCostFunction>);

bool SourceSnapshot::Engage(const ceres::Problem& problem, std::string* error) {
  std::vector<ceres::ResidualBlockId> residual_blocks;
  problem.GetResidualBlocks(&residual_blocks);
  return Engage(problem, residual_blocks, error);
}

bool SourceSnapshot::Engage(
    const ceres::Problem& problem,
    const std::vector<ceres::ResidualBlockId>& residual_blocks,
    std::string* error) {
  Disengage();
  std::vector<double*> blocks;
  // Per bound factor, the index into sources_ of each of its blocks (-1: not
  // a source); the pointers are filled in once sources_ stops growing.
  std::vector<std::pair<const DirectedCostFunction*, std::vector<int>>> found;
  const size_t n = residual_blocks.size();
  constexpr size_t kBlockAhead = 8, kCostAhead = 4;
  for (size_t r = 0; r < n; ++r) {
    const ceres::ResidualBlockId id = residual_blocks[r];
    // The residual blocks and their costs are scattered over the heap:
    // prefetch a later residual block, and the cost of a nearer one once its
    // block is in (issue #8: the type test stalled on memory). A prefetch
    // changes no result.
    if (r + kBlockAhead < n)
      __builtin_prefetch(residual_blocks[r + kBlockAhead]);
    if (r + kCostAhead < n) {
      __builtin_prefetch(problem.GetCostFunctionForResidualBlock(
          residual_blocks[r + kCostAhead]));
    }
    // DirectedCostFunction is final: an exact type test is the same as a
    // dynamic_cast and cheaper (this runs over every residual block of the
    // problem at every Solve).
    const ceres::CostFunction* cost =
        problem.GetCostFunctionForResidualBlock(id);
    if (typeid(*cost) != typeid(DirectedCostFunction)) continue;
    const auto* directed = static_cast<const DirectedCostFunction*>(cost);
    if (directed->snapshot() != this) continue;
    problem.GetParameterBlocksForResidualBlock(id, &blocks);
    std::vector<int> index(blocks.size(), -1);
    std::vector<size_t> source_indices;
    for (int source : directed->source_blocks()) {
      const double* live = blocks[source];
      auto it = source_index_.find(live);
      if (it == source_index_.end()) {
        it = source_index_.emplace(live, sources_.size()).first;
        sources_.push_back(
            {live, std::vector<double>(problem.ParameterBlockSize(live))});
      }
      index[source] = static_cast<int>(it->second);
      source_indices.push_back(it->second);
    }
    found.emplace_back(directed, std::move(index));
    bound_.emplace_back(id, std::move(source_indices));
  }
  for (const auto& [directed, index] : found) {
    std::vector<const double*> frozen(index.size(), nullptr);
    for (size_t i = 0; i < index.size(); ++i) {
      if (index[i] >= 0) frozen[i] = sources_[index[i]].frozen.data();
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
  sources_.clear();
  source_index_.clear();
  by_factor_.clear();
  bound_.clear();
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
  for (const Source& s : sources_) {
    for (size_t i = 0; i < s.frozen.size(); ++i) {
      change = std::max(change, std::abs(s.live[i] - s.frozen[i]));
    }
  }
  return change;
}

std::vector<ceres::ResidualBlockId>
SourceSnapshot::BoundBlocksWithMovedSources() const {
  std::vector<ceres::ResidualBlockId> ids;
  if (!engaged_) return ids;
  std::vector<char> moved(sources_.size(), 0);
  for (size_t i = 0; i < sources_.size(); ++i) {
    const Source& s = sources_[i];
    moved[i] = !std::equal(s.frozen.begin(), s.frozen.end(), s.live);
  }
  for (const auto& [id, sources] : bound_) {
    if (std::any_of(sources.begin(), sources.end(), [&](size_t i) {
          return moved[i] != 0;
        })) {
      ids.push_back(id);
    }
  }
  return ids;
}

void SourceSnapshot::CopyLive(std::vector<double>* out) const {
  out->clear();
  for (const Source& s : sources_) {
    out->insert(out->end(), s.live, s.live + s.frozen.size());
  }
}

double SourceSnapshot::MaxAbsSource() const {
  double m = 0.0;
  for (const Source& s : sources_) {
    for (double v : s.frozen) m = std::max(m, std::abs(v));
  }
  return m;
}

void SourceSnapshot::TakeSnapshot() {
  for (Source& s : sources_) {
    std::copy(s.live, s.live + s.frozen.size(), s.frozen.begin());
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

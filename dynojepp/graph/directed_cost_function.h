// The directed factor of paper Sec. IV ("Jacobian manipulation").
//
// DirectedCostFunction wraps any ceres::CostFunction and makes it directed
// with respect to a set of its parameter blocks, the *sources*: residuals are
// the inner cost's, the Jacobians of the non-source blocks are the inner
// cost's, and every requested source Jacobian is exactly zero. The factor
// still reads the sources' current values, so information flows from the
// sources into the other blocks and never back: in J^T J the factor adds no
// source-target cross terms and nothing to the source-source block.
//
// Directedness is a property of how a factor is *added* to a problem (the flow
// policy decides), never of a factor class. The inner cost is asked only for
// the Jacobians that are not zeroed, so no derivative work is spent on the
// sources.
//
// Optionally the factor is bound to a SourceSnapshot (source_snapshot.h): while
// that snapshot is engaged (during DirectedSolver::Solve with the frozen-source
// merit policy) the factor reads its sources' values frozen at the last
// linearisation point instead of their live values, which keeps Ceres' step
// acceptance consistent with the zeroed Jacobians. Unbound, or with the
// snapshot disengaged, it reads live values.
#ifndef DYNOJEPP_GRAPH_DIRECTED_COST_FUNCTION_H_
#define DYNOJEPP_GRAPH_DIRECTED_COST_FUNCTION_H_

#include <memory>
#include <vector>

#include "ceres/cost_function.h"
#include "ceres/types.h"
#include "dynojepp/graph/small_object_pool.h"

namespace dynojepp {

class SourceSnapshot;

class DirectedCostFunction final : public ceres::CostFunction,
                                   public PooledAllocation {
 public:
  // source_blocks are indices into inner's parameter blocks; each must be
  // valid and given at most once (checked: an invalid list aborts with a
  // message, since it is a programming error).
  DirectedCostFunction(ceres::CostFunction* inner,
                       std::vector<int> source_blocks,
                       ceres::Ownership ownership = ceres::TAKE_OWNERSHIP);
  ~DirectedCostFunction() override;

  bool Evaluate(double const* const* parameters,
                double* residuals,
                double** jacobians) const override;

  const ceres::CostFunction& inner() const { return *inner_; }
  const std::vector<int>& source_blocks() const { return source_blocks_; }
  bool IsSource(int block) const { return is_source_[block]; }

  // Binds the factor to `snapshot` (not owned; nullptr unbinds).
  void set_snapshot(const SourceSnapshot* snapshot) { snapshot_ = snapshot; }
  const SourceSnapshot* snapshot() const { return snapshot_; }

 private:
  bool EvaluateAt(double const* const* parameters,
                  double* residuals,
                  double** jacobians) const;

  ceres::CostFunction* inner_;
  ceres::Ownership ownership_;
  std::vector<int> source_blocks_;
  std::vector<bool> is_source_;
  const SourceSnapshot* snapshot_ = nullptr;
};

// Convenience: new DirectedCostFunction(inner, sources) taking ownership.
ceres::CostFunction* MakeDirected(ceres::CostFunction* inner,
                                  std::vector<int> source_blocks);
// The same, bound to `snapshot` (see set_snapshot()).
ceres::CostFunction* MakeDirected(ceres::CostFunction* inner,
                                  std::vector<int> source_blocks,
                                  const SourceSnapshot* snapshot);

}  // namespace dynojepp

#endif  // DYNOJEPP_GRAPH_DIRECTED_COST_FUNCTION_H_

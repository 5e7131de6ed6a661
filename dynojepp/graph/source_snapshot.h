// The frozen-source merit function for directed problems (DESIGN.md §2,
// "Known pitfall"; the policy is chosen and measured in directed_solver.h).
//
// A directed factor r(s, t) reports dr/ds = 0 for its source blocks s. Ceres'
// trust-region step is accepted by comparing the model decrease, computed with
// that zeroed Jacobian, to the true cost decrease, in which r reads the *moved*
// sources s + ds. The two disagree to first order, so Levenberg-Marquardt
// rejects good steps. SourceSnapshot makes them agree: while it is engaged,
// every DirectedCostFunction bound to it evaluates with frozen copies of its
// sources in place of the live ones. The merit function is then
// m(x) = f_upstream(s) + sum_directed |r(s_frozen, t)|^2, whose derivative is
// exactly the zeroed-Jacobian one. Two refresh modes:
//
//  * per solve (the default): the copies are taken by Engage() / Refreeze(),
//    i.e. between ceres::Solve calls (DirectedSolver re-solves until the
//    sources stop moving);
//  * at every linearisation point: the snapshot is the Problem's
//    ceres::EvaluationCallback and copies the sources at every
//    PrepareForEvaluation with evaluate_jacobians = true. This is the
//    textbook merit, but Ceres 2.1's TrustRegionStepEvaluator keeps the
//    accepted *candidate* cost (computed with the previous snapshot) as the
//    reference for the next step, so every refresh shifts the reference by
//    f_dir(s_old, t) - f_dir(s_new, t) and steps get rejected (measured in
//    directed_solver.h). Kept for the measurement, not as a default.
//
// Where the values come from: with an evaluation callback, Ceres 2.1 copies
// its state into the user's parameter blocks before every
// PrepareForEvaluation, but hands CostFunction::Evaluate pointers into its own
// state vectors (x and the candidate x + dx), not the user's blocks (both
// facts checked by test/graph/source_snapshot_test.cc). So the snapshot copies
// the user's blocks in the callback and keys the frozen copies by factor: at
// Engage() each bound DirectedCostFunction is given the frozen copy of each
// of its sources. A cost function object shared by residual blocks with
// different sources is therefore rejected.
#ifndef DYNOJEPP_GRAPH_SOURCE_SNAPSHOT_H_
#define DYNOJEPP_GRAPH_SOURCE_SNAPSHOT_H_

#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "ceres/evaluation_callback.h"
#include "ceres/problem.h"

namespace dynojepp {

class DirectedCostFunction;

class SourceSnapshot final : public ceres::EvaluationCallback {
 public:
  SourceSnapshot() = default;
  SourceSnapshot(const SourceSnapshot&) = delete;
  SourceSnapshot& operator=(const SourceSnapshot&) = delete;

  // Collects the source blocks of every DirectedCostFunction of `problem`
  // bound to this snapshot, copies their current values and starts the
  // substitution. Call right before ceres::Solve (DirectedSolver::Solve does).
  // Returns false (and stays disengaged) with a message in *error if one
  // bound cost function object is shared by residual blocks with different
  // source blocks.
  bool Engage(const ceres::Problem& problem, std::string* error = nullptr);
  // As Engage, over the residual blocks `residuals` of `problem` only (in
  // that order; e.g. one stage's factors of a larger problem, in the order
  // of that stage's sub-problem).
  bool Engage(const ceres::Problem& problem,
              const std::vector<ceres::ResidualBlockId>& residuals,
              std::string* error = nullptr);
  // Stops the substitution: directed factors read live values again (as
  // Problem::Evaluate, ceres::Covariance and plain residual evaluations after
  // a solve must).
  void Disengage();
  bool engaged() const { return engaged_; }

  // Whether PrepareForEvaluation(evaluate_jacobians = true) refreshes the
  // copies (the per-linearisation mode). Default false.
  void set_refresh_at_linearisation(bool refresh) {
    refresh_at_linearisation_ = refresh;
  }
  bool refresh_at_linearisation() const { return refresh_at_linearisation_; }

  // Copies the sources' current values; returns the largest absolute change
  // of any source coordinate since the previous copy (0 when not engaged).
  double Refreeze();
  // The largest absolute value of any source coordinate (for tolerances).
  double MaxAbsSource() const;
  // The largest |live - frozen| over the source coordinates.
  double MaxDisplacement() const;
  // While engaged: the residual blocks of the bound factors (in the
  // problem's residual order) with at least one source whose live value
  // differs from its frozen copy. DirectedSolver re-evaluates only these to
  // turn Ceres' (frozen-source) final cost into the true one.
  std::vector<ceres::ResidualBlockId> BoundBlocksWithMovedSources() const;
  // The live source values, concatenated in a fixed order (the order in which
  // Engage() met the blocks; stable between Engage() calls).
  void CopyLive(std::vector<double>* out) const;

  void PrepareForEvaluation(bool evaluate_jacobians,
                            bool new_evaluation_point) override;

  // For a bound factor, while engaged: per parameter block of the factor the
  // frozen copy of that source, nullptr for non-source blocks. nullptr if not
  // engaged or `factor` was not collected by Engage().
  const std::vector<const double*>* FrozenSources(
      const DirectedCostFunction* factor) const;

  // Number of PrepareForEvaluation calls since construction, and of those
  // that took a snapshot (linearisation points). For diagnostics and tests.
  int num_callbacks() const { return num_callbacks_; }
  int num_snapshots() const { return num_snapshots_; }
  int num_tracked_blocks() const { return static_cast<int>(sources_.size()); }

 private:
  void TakeSnapshot();

  bool engaged_ = false;
  bool refresh_at_linearisation_ = false;
  int num_callbacks_ = 0;
  int num_snapshots_ = 0;
  // The source blocks in the order Engage() met them (the problem's residual
  // order, never their addresses) with their frozen copies, and the index of
  // each block in that list. Every pass over the sources goes through the
  // list, so CopyLive() and the reductions do not depend on the heap.
  struct Source {
    const double* live = nullptr;
    std::vector<double> frozen;
  };
  std::vector<Source> sources_;
  std::unordered_map<const double*, size_t> source_index_;
  std::unordered_map<const DirectedCostFunction*, std::vector<const double*>>
      by_factor_;
  // Each bound residual block with the indices into sources_ of its sources.
  std::vector<std::pair<ceres::ResidualBlockId, std::vector<size_t>>> bound_;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_GRAPH_SOURCE_SNAPSHOT_H_

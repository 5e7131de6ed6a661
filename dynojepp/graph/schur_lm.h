// A Levenberg-Marquardt minimiser for one stage of a Window, in place of
// ceres::Solve (issue #8, README "Performance", session 12).
//
// It solves the same problem as ceres::Solve on the window's ceres::Problem
// with every block outside the stage held constant: the same cost
// functions, losses (Ceres' corrector: the residuals and Jacobians rescaled
// with Triggs' second-order correction) and manifolds, Ceres' trust-region
// Levenberg-Marquardt (damping diag(J^T J) / radius, clamped to
// [min_lm_diagonal, max_lm_diagonal]; the radius updated from the step
// quality as Ceres does) and its ITERATIVE_SCHUR + JACOBI linear solver:
// conjugate gradients on the Schur complement of the eliminated blocks
// (below), with the block diagonal of F^T F as the preconditioner and the
// Nash-Sofer test (eta) ending CG. What it does not do is Ceres' generic work
// per solve and per residual block: no program reduction and reordering, no
// block-sparse matrix built per solve, no sentinel fill and check of every
// output, no dynamic-size products for the manifolds' Jacobians and the
// Schur complement (fixed-size kernels for the 3 x 3, 3 x 6 and 6 x 6 cells
// of point and pose blocks; a point whose observations each have one pose
// block is eliminated in one fused pass over them, without the rows of the
// intermediate F x), and no Jacobian evaluation at an iterate that a
// callback ends the solve at (Ceres evaluates the Jacobian at every accepted
// point before it runs the callbacks; the remaining-decrease criterion ends
// most estimation stages there).
//
// The eliminated ("E") blocks are Ceres' (ComputeStableSchurOrdering): the
// stage's variable blocks in Ceres' program order (Window::ProgramOrder),
// stably sorted by their number of neighbours, taken greedily, each
// blocking its neighbours (blocks of tangent size over 16 stay in F): the
// points and, where the independent set takes them, some poses and
// motions. The blocks' columns are in program order, E first. Not bit for
// bit Ceres (other summation orders: Ceres also reorders the residual
// blocks), but the same solver up to round-off: on 60 frames of the
// recorded exp03 run every estimation stage took Ceres' LM iteration count
// and its CG count within one, and the estimates stayed within 1.5e-9 of
// Ceres' (test/pipeline, NativeEstimationSolvesAsCeres).
//
// Supported: options.minimizer_type TRUST_REGION with LEVENBERG_MARQUARDT,
// monotonic steps, no inner iterations, linear_solver_type ITERATIVE_SCHUR
// with preconditioner_type JACOBI (implicit Schur complement) or an exact
// linear solver (DENSE_NORMAL_CHOLESKY, DENSE_QR, SPARSE_NORMAL_CHOLESKY,
// DENSE_SCHUR, SPARSE_SCHUR), no bounds and no evaluation callback on the
// problem (the window's has none). For the exact solvers the step is the
// exact solution of the damped normal equations whatever the
// factorisation, so SchurLm solves them all one way: no eliminated blocks,
// the blocks in reverse Cuthill-McKee order, J^T J + D assembled over its
// envelope in that order and factored by Cholesky there (the planning and
// prediction stages are chains, and a joint stage nearly so: the envelope
// is a band; a problem whose envelope stays wide, such as a whole
// bundle-adjustment window, costs up to a dense factorisation, which is why
// DynoJeppSystem keeps CG for the estimation stage). The linear solver
// reports one iteration per step.
// SchurLmSupports() says whether `options` are. Jacobi scaling is not done
// (it changes neither Ceres' LM step nor its CG iterates, README
// "Performance", session 10), nor are the options' time limits and logging.
//
// The summary is filled as ceres::Solve fills it where DirectedSolver reads
// it: costs (with the fixed cost of the factors touching no stage block),
// termination type and message, step counts (iteration 0 counted as a
// successful step), per-iteration summaries (trust-region radius and CG
// iterations), evaluation counts and times. Callbacks are run after every
// iteration with the fields this library's callbacks read (iteration,
// step_is_successful, cost, cost_change); a callback that returns
// SOLVER_TERMINATE_SUCCESSFULLY ends it with USER_SUCCESS, SOLVER_ABORT
// with USER_FAILURE. The blocks hold the iterate at every callback
// (update_state_every_iteration) and the last accepted iterate at the end;
// on FAILURE they are restored to their values on entry, as Ceres leaves
// them.
#ifndef DYNOJEPP_GRAPH_SCHUR_LM_H_
#define DYNOJEPP_GRAPH_SCHUR_LM_H_

#include <memory>
#include <string>
#include <vector>

#include "ceres/solver.h"
#include "dynojepp/graph/window.h"

namespace dynojepp {

// Whether SchurLmSolve handles `options` (false: use ceres::Solve), with the
// reason in `why` if not.
bool SchurLmSupports(const ceres::Solver::Options& options,
                     std::string* why = nullptr);

// Minimises the stage of `window` whose variable blocks are `variable` (each
// variable in window->problem(); every other block is held constant). With
// fixed_factors, the factors touching no stage block count as in
// ceres::Solve on the whole window (their cost is summary.fixed_cost);
// without, the problem is the stage's own factors, as ceres::Solve on
// Window::SubProblem(variable) (fixed cost 0).
// SchurLmSolve's buffers (residuals, Jacobians, the structure of the
// stage, CG vectors), kept with their capacity from one solve to the next:
// a caller that solves a stage of similar size every frame passes the same
// workspace and allocates nothing per solve once it has grown (issue #8).
// It holds no state a solve reads: every solve rebuilds what it uses, so a
// solve with a workspace is the same solve, bit for bit, as one without.
// One solve at a time per workspace.
class SchurLmWorkspace {
 public:
  SchurLmWorkspace();
  ~SchurLmWorkspace();
  SchurLmWorkspace(const SchurLmWorkspace&) = delete;
  SchurLmWorkspace& operator=(const SchurLmWorkspace&) = delete;

 private:
  friend void SchurLmSolve(const ceres::Solver::Options&,
                           Window*,
                           const std::vector<Key>&,
                           ceres::Solver::Summary*,
                           bool,
                           SchurLmWorkspace*,
                           bool,
                           bool);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// `workspace`: nullptr for buffers of this solve alone.
//
// first_candidate_jacobians: the first step's candidate is evaluated with
// its Jacobians, not by its cost alone; if the step is taken, they are the
// linearisation at the new iterate, and the cost-only evaluation is saved
// (a stage that takes two steps or more: the estimation stage, where that
// evaluation is ~0.23 ms of a ~13.6 ms step on the bench, issue #8). A
// rejected step costs the Jacobians in vain; a candidate whose Jacobians
// fail to evaluate is judged by its cost alone, as without. The solve is
// the same bit for bit when the stage's cost functions compute the same
// residuals with and without Jacobians (this library's analytic estimation
// factors do), otherwise the same up to their round-off: Ceres' automatic
// differentiation of the ESDF's interpolation (the planning stage's
// obstacle factors) differs from its plain evaluation by ~1e-14, which
// the trust-region radius and the closed loop carry on.
//
// chain_preconditioner: CG's preconditioner takes the F blocks of each
// chain of two or more (BlockInfo::chain, Window::SetChain: e.g. one
// object's motions) together: their whole block of F^T F + D_F, not its
// diagonal blocks alone, ordered by frame and factored by Cholesky over its
// envelope (a chain's blocks couple mostly to their neighbours in the
// chain: a band, and a dense corner where a prior spans several). Every
// other F block keeps its JACOBI block. A block of a chain of two or more
// is then never eliminated (it stays in F even where the independent set
// above would take it), so that the chain's couplings are in F^T F. This is no
// longer Ceres' JACOBI or its elimination, so the CG iterates, and hence the
// solve up to CG's tolerance, differ from Ceres'; the step CG converges to
// is the same. Measured on the reference scene (README "Performance",
// session 23): the estimation stage's CG iterations per frame 14 -> 7; in
// the closed loop it is not better for it (DynoJeppConfig::
// chain_preconditioner, off by default). Without chains in the stage it
// changes nothing.
void SchurLmSolve(const ceres::Solver::Options& options,
                  Window* window,
                  const std::vector<Key>& variable,
                  ceres::Solver::Summary* summary,
                  bool fixed_factors = true,
                  SchurLmWorkspace* workspace = nullptr,
                  bool first_candidate_jacobians = false,
                  bool chain_preconditioner = false);

}  // namespace dynojepp

#endif  // DYNOJEPP_GRAPH_SCHUR_LM_H_

// Marginalisation of window blocks into a linear Gaussian prior (Schur
// complement), as in VINS-Mono/Fusion (marginalization_factor.cpp), OKVIS
// (MarginalizationError.cpp), fuse (marginalize_variables.cpp) and basalt
// (marg_helper.cpp).
//
// Given the blocks M to marginalise, the Markov blanket is every factor that
// touches M, restricted to *undirected estimation* factors: directed factors
// and factors owned by prediction or planning never enter the prior (their
// source Jacobians are zero by design) and are simply removed with M. The
// blanket is linearised at the current values with
// Problem::EvaluateResidualBlock (robust loss applied, Jacobians in the
// manifolds' tangent spaces, constant blocks skipped), giving
//   H = J^T J,  g = J^T r   over [M, K],  K the kept blocks of the blanket.
// M is eliminated with the Schur complement
//   H* = H_KK - H_KM H_MM^+ H_MK,   g* = g_K - H_KM H_MM^+ g_M,
// where H_MM^+ is the pseudo-inverse keeping eigenvalues above a relative
// threshold (eps * lambda_max). H* = U S U^T is then factored keeping the
// eigenvalues above the same relative threshold, and the prior is
//   r(x) = r0 + J_p * Minus(x, x0),  J_p = S^{1/2} U^T,  r0 = S^{-1/2} U^T g*,
// stored with the linearisation point x0 of K (Minus through each block's
// manifold). Without the relative threshold the marginal Hessian drifts
// indefinite over many marginalisations.
//
// The blanket factors, M and every other factor touching M are removed from
// the window, and the prior (a MarginalPriorFactor owned by estimation) is
// added over K.
#ifndef DYNOJEPP_GRAPH_MARGINALIZER_H_
#define DYNOJEPP_GRAPH_MARGINALIZER_H_

#include <map>
#include <set>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "ceres/cost_function.h"
#include "ceres/manifold.h"
#include "dynojepp/geometry/tangent_jacobians.h"
#include "dynojepp/graph/window.h"

namespace dynojepp {

// The prior r(x) = r0 + J * [Minus(x_1, x0_1); ...; Minus(x_n, x0_n)] over a
// dynamic number of blocks. Jacobians are returned in ambient coordinates as
// J_i * D_i with D_i * PlusJacobian(x_i) = d Minus(x_i [+] d, x0_i) / d d, so
// that the tangent-space Jacobian Ceres forms is exact away from x0 too (for
// SE3Manifold blocks d Minus/d d = Jr^{-1}(Minus(x, x0)) in closed form,
// SE3RightJacobianInverse, or by automatic differentiation with
// `reference_jacobians`; for Euclidean blocks it is I, for other manifolds
// central differences). Evaluate allocates nothing for Euclidean and SE(3)
// blocks of a prior of up to 512 tangent dimensions, and skips the zero rows
// of an upper-triangular J.
class MarginalPriorFactor final : public ceres::CostFunction,
                                  public TangentJacobians {
 public:
  struct BlockSpec {
    int size = 0;
    int tangent_size = 0;
    const ceres::Manifold* manifold = nullptr;  // not owned; nullptr = R^n
    std::vector<double> x0;                     // linearisation point
  };

  MarginalPriorFactor(std::vector<BlockSpec> blocks,
                      Eigen::MatrixXd J,
                      Eigen::VectorXd r0,
                      bool reference_jacobians = false,
                      Eigen::MatrixXd JtJ = Eigen::MatrixXd(),
                      Eigen::VectorXd Jtr0 = Eigen::VectorXd());

  bool Evaluate(double const* const* parameters,
                double* residuals,
                double** jacobians) const override;
  // TangentJacobians: J_i d Minus(x_i [+] d, x0_i) / d d directly (for an
  // SE3Manifold block J_i Jr^{-1}(Minus(x_i, x0_i)), without the ambient
  // round trip through MinusJacobian and PlusJacobian). In the reference
  // mode (`reference_jacobians`): the reference ambient Jacobians times
  // each block's PlusJacobian, as Ceres forms them.
  bool EvaluateTangent(double const* const* parameters,
                       double* residuals,
                       double** jacobians) const override;
  int TangentSize(int i) const override { return blocks_[i].tangent_size; }

  const std::vector<BlockSpec>& blocks() const { return blocks_; }
  const Eigen::MatrixXd& jacobian() const { return J_; }
  const Eigen::VectorXd& r0() const { return r0_; }
  // The prior's Hessian J^T J in the stacked tangent space at x0.
  Eigen::MatrixXd Hessian() const { return J_.transpose() * J_; }

  // With JtJ = J^T J and Jtr0 = J^T r0 given at construction (the
  // marginaliser passes H*, g* of its Cholesky path, equal to round-off):
  // the Gauss-Newton terms at x in the blocks' tangent spaces,
  //   H = D^T J^T J D,  g = D^T (J^T r0 + J^T J Minus(x, x0)),
  // D = blockdiag(d Minus(x_i [+] d, x0_i) / d d), without forming the
  // Jacobian (how the next marginalisation linearises this prior: O(n^2)
  // instead of O(n^2 rows)). False without them, for a generic-manifold
  // block, or if Minus fails.
  bool has_normal_equations() const {
    return JtJ_.rows() == J_.cols() && Jtr0_.size() == J_.cols() &&
           J_.cols() > 0;
  }
  bool TangentNormalEquations(double const* const* parameters,
                              Eigen::MatrixXd* H,
                              Eigen::VectorXd* g) const;

 private:
  enum class Kind { kEuclidean, kSE3, kGeneric };
  // Evaluate (ambient Jacobians) and EvaluateTangent (tangent = true).
  bool Compute(double const* const* parameters,
               double* residuals,
               double** jacobians,
               bool tangent) const;
  // The implementation before issue #8 (dynamic-size products, automatic
  // differentiation of the SE(3) Minus-of-Plus Jacobian).
  bool EvaluateReference(double const* const* parameters,
                         double* residuals,
                         double** jacobians) const;

  std::vector<BlockSpec> blocks_;
  std::vector<Kind> kinds_;
  std::vector<int> tangent_offsets_;
  Eigen::MatrixXd J_;
  // J_ row-major, for the Jacobians' row-by-row products (Compute).
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>
      J_rows_;
  Eigen::VectorXd r0_;
  Eigen::MatrixXd JtJ_;
  Eigen::VectorXd Jtr0_;
  bool reference_jacobians_ = false;
  bool upper_triangular_ = false;
};

class Marginalizer {
 public:
  struct Options {
    // Eigenvalues below eps * lambda_max are treated as zero, both when
    // inverting H_MM and when factoring the marginal H*.
    double relative_eigenvalue_threshold = 1e-12;
    // The implementation before issue #8: eigendecompositions for every
    // inverse and square root, and priors whose Jacobians use automatic
    // differentiation (for tests and the bench's "refmarg" ablation).
    bool reference_factorizations = false;
    // Fill Report::min_eigenvalue / max_eigenvalue (an eigenvalues-only
    // decomposition of H*) also when the Cholesky path needs no eigenvalues;
    // without it they are 0 on that path.
    bool report_eigenvalues = false;
    // MarginalizeGroups: move the information that the groups' priors hold
    // about blocks kept by two or more of them (the ego poses all object
    // groups keep) into one more prior over just those blocks. Each group
    // prior over its own blocks O and the shared blocks P, H = [A B; B^T C]
    // (g = [a; c]), becomes the rows J_O = [L^T, L^{-1} B], r_O = L^{-1} a
    // (A = L L^T, certified Cholesky; a group whose A fails keeps its prior
    // whole) and leaves S = C - B^T A^{-1} B, s = c - B^T A^{-1} a for the
    // shared prior, which is a square root of their sum. The sum of the
    // priors is the same function of the blocks (cost, gradient and Hessian,
    // the constant kept by an extra row of zeros), with fewer Jacobian
    // entries: per object dim(O) rows instead of dim(O) + dim(P), and one
    // dim(P) block instead of one per group (issue #8). The shared prior's
    // Report is appended after the groups'. Off in the reference mode.
    bool merge_shared_blocks = false;
    // With merge_shared_blocks: keep the cost constant of the unmerged sum
    // (the row of zeros above, from a square root of every group's S). False:
    // the merged priors are the same function of the blocks up to a constant
    // (the same gradient and Hessian everywhere), each with minimum 0 as
    // every other prior (the cost lower by sum_g s_g^T S_g^+ s_g - s^T S^+ s
    // >= 0), without a factorisation of each group's S (120 x 120 on the
    // bench); only cost values and Ceres' relative function tolerance see
    // the constant (issue #8, README session 20).
    bool merged_cost_constant = true;
    // Eliminate the blocks of M that no factor couples to each other (the
    // points) in batches: H_RR -= W W^T, W the stacked H_Re F_e with
    // F_e F_e^T = H_ee^+, one symmetric rank update per batch of points
    // instead of one dense product per point (issue #8: a generation of
    // static tracks leaving the window). The same Schur complement up to
    // round-off; false: one update per point as before. Off in the
    // reference mode.
    bool batched_point_elimination = true;
  };

  struct Report {
    int num_marginalized_blocks = 0;
    int num_kept_blocks = 0;
    int num_blanket_factors = 0;
    int num_dropped_factors = 0;  // directed / non-estimation factors removed
    int marginalized_dim = 0;
    int kept_dim = 0;
    int prior_rank = 0;
    // H* before truncation (symmetrised) and its eigenvalue range, for
    // monitoring its conditioning (the range only when an eigendecomposition
    // ran: Options::report_eigenvalues or a truncating H*; 0 otherwise).
    Eigen::MatrixXd marginal_hessian;
    double min_eigenvalue = 0.0;
    double max_eigenvalue = 0.0;
    // How H* was factored: "cholesky" (certified full rank), "partitioned"
    // or "truncated" (certified rank-deficient roots), "eigen" (the
    // eigendecomposition: the reference mode and the fallback); "" if no
    // prior was computed.
    const char* square_root = "";
    ceres::ResidualBlockId prior = nullptr;  // nullptr if nothing was kept
  };

  // One part of a grouped marginalisation (MarginalizeGroups): the blocks
  // `keys` are eliminated from the factors `factors` alone, which become one
  // prior over the other blocks they touch. A substitution conditions a
  // marginalised block `from` on a kept block `to` in this group's
  // linearisation: Minus(from) = A Minus(to) (tangent Jacobian A, e.g. the
  // adjoint that moves `from` rigidly with `to`), so the group's factors
  // carry their information about `from` over to `to` instead of sharing
  // `from` with the other groups.
  struct Substitution {
    Key from;
    Key to;
    Eigen::MatrixXd A;  // tangent(from) x tangent(to)
  };
  // A shared factor enters several groups, each with a weight (its
  // information scaled by the weight; the weights of a factor over all
  // groups sum to 1). Since the Schur complement is concave in the
  // information, S(A + B) >= S(A) + S(B), splitting a factor between groups
  // that each eliminate the same block gives priors whose sum is never more
  // informative than the exact prior (conservative), unlike a substitution.
  struct SharedFactor {
    ceres::ResidualBlockId id = nullptr;
    double weight = 0.0;
  };
  struct Group {
    std::vector<Key> keys;
    std::vector<ceres::ResidualBlockId> factors;
    std::vector<Substitution> substitutions;
    std::vector<SharedFactor> shared;
    // This group's share of the common part (MarginalizeGroups' `common`).
    double common_weight = 0.0;
  };
  // Factors shared by every group with a common_weight (the weights sum to
  // 1): `keys` are eliminated from `factors` once, and each group adds its
  // share of the resulting dense system before its own elimination; the
  // common part's blocks that a group marginalises must be among its keys.
  struct Common {
    std::vector<Key> keys;
    std::vector<ceres::ResidualBlockId> factors;
  };

  Marginalizer() = default;
  explicit Marginalizer(const Options& options) : options_(options) {}

  // Marginalises `keys` out of `window`. Returns false (the window unchanged)
  // with a message in `error` if a key is unknown or a blanket factor fails
  // to evaluate.
  bool Marginalize(const std::vector<Key>& keys,
                   Window* window,
                   Report* report,
                   std::string* error) const;

  // Marginalises the union of the groups' keys, one prior per group (in
  // order; `reports` gets one Report per group, then, with
  // Options::merge_shared_blocks, one for the shared blocks' prior). Every
  // undirected estimation factor touching a marginalised block must be in
  // exactly one group's `factors` or in `shared` lists whose weights sum to 1,
  // and a group's factors may touch marginalised blocks only among its own keys
  // and substitutions (false, the window unchanged, otherwise). A key may be
  // eliminated by several groups (each from its own factors). With one
  // group holding every key and the whole blanket this is Marginalize. The
  // sum of the groups' priors approximates the exact (dense) prior while
  // keeping the priors sparse across groups: a block common to two groups
  // is either eliminated in both from shares of the factors that couple it
  // (conservative) or eliminated in one and substituted in the other.
  bool MarginalizeGroups(const std::vector<Group>& groups,
                         Window* window,
                         std::vector<Report>* reports,
                         std::string* error,
                         const Common* common = nullptr) const;

 private:
  struct Prior;
  // A dense information term over `keys` (tangent spaces, in order).
  struct Dense {
    std::vector<Key> keys;
    Eigen::MatrixXd H;
    Eigen::VectorXd g;
  };
  // The prior of eliminating `marg` from `blanket` plus `weight` x `extra`
  // (the window unchanged), factored by FactorPrior unless `factor` is
  // false (then only its JtJ = H*, Jtr0 = g*); with `reduced` set, the
  // reduced system (not factored) instead.
  bool ComputePrior(const std::set<Key>& marg,
                    const std::vector<ceres::ResidualBlockId>& blanket,
                    const std::map<ceres::ResidualBlockId, double>& weights,
                    const std::vector<Substitution>& substitutions,
                    const Window& window,
                    Prior* prior,
                    Report* report,
                    std::string* error,
                    const Dense* extra = nullptr,
                    double weight = 0.0,
                    Dense* reduced = nullptr,
                    bool factor = true) const;
  // Factors an unfactored prior (a square root of its JtJ, Jtr0 by
  // SquareRoot) and sets the report's square-root fields and prior_rank;
  // nothing if it is factored.
  void FactorPrior(Prior* prior, Report* report) const;

  // Options::merge_shared_blocks: rewrites `priors`, all unfactored
  // (ComputePrior's factor = false), and their reports in place and fills
  // `merged`; the priors it does not split stay unfactored (FactorPrior).
  // False (nothing changed) if a prior is factored, no block is kept by two
  // priors or no group could be split.
  bool MergeSharedBlocks(std::vector<Prior>* priors,
                         std::vector<Report>* reports,
                         Prior* merged,
                         Report* merged_report) const;

  Options options_;
};

namespace internal {

// For a symmetric PSD A (n x n) of rank r < n with [A B] rows of a PSD
// matrix (so B's columns lie in A's range) and a in A's range: J (r x n), Y
// (r x m) and y with J^T J = A, J^T Y = B and J^T y = a, by pivoted
// Cholesky (the largest remaining diagonal of the Schur complement first,
// P A P^T = R^T R with R upper trapezoidal, stopped when every remaining
// pivot is below eps * ||A||_F): J = R P, Y = R_11^{-T} (P B)_r. False
// unless the truncation is certified: ||A - J^T J||_F and ||B - J^T Y||_F
// within 1e-9 of ||A||_F and max(||A||_F, ||B||_F).
// JtJ (optional) receives J^T J. `norm` (>= 0) replaces ||A||_F as the
// scale of the threshold and the certificate (the norm of the system A is
// part of). Exposed for its test.
bool TruncatedRoot(const Eigen::MatrixXd& A,
                   const Eigen::MatrixXd& B,
                   const Eigen::VectorXd& a,
                   double eps,
                   Eigen::MatrixXd* J,
                   Eigen::MatrixXd* Y,
                   Eigen::VectorXd* y,
                   Eigen::MatrixXd* JtJ = nullptr,
                   double norm = -1.0);

}  // namespace internal

}  // namespace dynojepp

#endif  // DYNOJEPP_GRAPH_MARGINALIZER_H_

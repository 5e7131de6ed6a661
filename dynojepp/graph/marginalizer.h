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

#include <string>
#include <vector>

#include "Eigen/Core"
#include "ceres/cost_function.h"
#include "ceres/manifold.h"
#include "dynojepp/graph/window.h"

namespace dynojepp {

// The prior r(x) = r0 + J * [Minus(x_1, x0_1); ...; Minus(x_n, x0_n)] over a
// dynamic number of blocks. Jacobians are returned in ambient coordinates as
// J_i * D_i with D_i * PlusJacobian(x_i) = d Minus(x_i [+] d, x0_i) / d d, so
// that the tangent-space Jacobian Ceres forms is exact away from x0 too (for
// SE3Manifold blocks d Minus/d d is computed by automatic differentiation, for
// Euclidean blocks it is I, for other manifolds by central differences).
class MarginalPriorFactor final : public ceres::CostFunction {
 public:
  struct BlockSpec {
    int size = 0;
    int tangent_size = 0;
    const ceres::Manifold* manifold = nullptr;  // not owned; nullptr = R^n
    std::vector<double> x0;                     // linearisation point
  };

  MarginalPriorFactor(std::vector<BlockSpec> blocks,
                      Eigen::MatrixXd J,
                      Eigen::VectorXd r0);

  bool Evaluate(double const* const* parameters,
                double* residuals,
                double** jacobians) const override;

  const std::vector<BlockSpec>& blocks() const { return blocks_; }
  const Eigen::MatrixXd& jacobian() const { return J_; }
  const Eigen::VectorXd& r0() const { return r0_; }
  // The prior's Hessian J^T J in the stacked tangent space at x0.
  Eigen::MatrixXd Hessian() const { return J_.transpose() * J_; }

 private:
  std::vector<BlockSpec> blocks_;
  std::vector<int> tangent_offsets_;
  Eigen::MatrixXd J_;
  Eigen::VectorXd r0_;
};

class Marginalizer {
 public:
  struct Options {
    // Eigenvalues below eps * lambda_max are treated as zero, both when
    // inverting H_MM and when factoring the marginal H*.
    double relative_eigenvalue_threshold = 1e-12;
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
    // monitoring its conditioning.
    Eigen::MatrixXd marginal_hessian;
    double min_eigenvalue = 0.0;
    double max_eigenvalue = 0.0;
    ceres::ResidualBlockId prior = nullptr;  // nullptr if nothing was kept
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

 private:
  Options options_;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_GRAPH_MARGINALIZER_H_

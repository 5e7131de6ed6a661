#include "dynojepp/graph/marginalizer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "Eigen/Cholesky"
#include "Eigen/Eigenvalues"
#include "ceres/jet.h"
#include "dynojepp/geometry/se3.h"
#include "dynojepp/geometry/se3_jacobians.h"
#include "dynojepp/geometry/se3_manifold.h"

namespace dynojepp {
namespace {

using MatrixRM =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// A = d Minus(x [+] d, x0) / d d at d = 0 (tangent x tangent), the reference
// implementation: automatic differentiation for SE3Manifold blocks.
Eigen::MatrixXd MinusOfPlusJacobian(const MarginalPriorFactor::BlockSpec& spec,
                                    const double* x) {
  const int t = spec.tangent_size;
  if (spec.manifold == nullptr) return Eigen::MatrixXd::Identity(t, t);
  if (dynamic_cast<const SE3Manifold*>(spec.manifold) != nullptr) {
    using Jet = ceres::Jet<double, 6>;
    const SE3<Jet> x0_inv =
        SE3d::FromArray(spec.x0.data()).inverse().cast<Jet>();
    const SE3<Jet> xj = SE3d::FromArray(x).cast<Jet>();
    Eigen::Matrix<Jet, 6, 1> d;
    for (int i = 0; i < 6; ++i) d[i] = Jet(0.0, i);
    const Eigen::Matrix<Jet, 6, 1> e = (x0_inv * xj * SE3<Jet>::Exp(d)).Log();
    Eigen::MatrixXd A(6, 6);
    for (int r = 0; r < 6; ++r) A.row(r) = e[r].v.transpose();
    return A;
  }
  // A generic manifold: central differences through Plus and Minus.
  constexpr double kStep = 1e-6;
  Eigen::MatrixXd A(t, t);
  std::vector<double> delta(t, 0.0), xp(spec.size), xm(spec.size);
  Eigen::VectorXd ep(t), em(t);
  for (int j = 0; j < t; ++j) {
    delta[j] = kStep;
    spec.manifold->Plus(x, delta.data(), xp.data());
    delta[j] = -kStep;
    spec.manifold->Plus(x, delta.data(), xm.data());
    delta[j] = 0.0;
    spec.manifold->Minus(xp.data(), spec.x0.data(), ep.data());
    spec.manifold->Minus(xm.data(), spec.x0.data(), em.data());
    A.col(j) = (ep - em) / (2 * kStep);
  }
  return A;
}

// Pseudo-inverse of a symmetric PSD matrix keeping eigenvalues above
// eps * lambda_max.
Eigen::MatrixXd PseudoInverse(const Eigen::MatrixXd& H, double eps) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(H);
  const Eigen::VectorXd& l = es.eigenvalues();
  const double lmax = l.size() > 0 ? l.maxCoeff() : 0.0;
  Eigen::VectorXd inv = Eigen::VectorXd::Zero(l.size());
  for (int i = 0; i < l.size(); ++i) {
    if (lmax > 0.0 && l[i] > eps * lmax) inv[i] = 1.0 / l[i];
  }
  return es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose();
}

// The eigenvalue threshold eps * norm with a round-off margin for an n x n
// factorisation: the shift of the certificates (CertifiedCholesky,
// SquareRootConstant) and the pivot bound of TruncatedRoot.
double ThresholdWithMargin(double eps, Eigen::Index n, double norm) {
  return (eps + 8.0 * static_cast<double>(n) *
                    std::numeric_limits<double>::epsilon()) *
         norm;
}

// True, with `llt` the Cholesky factorisation of the symmetric H, if every
// eigenvalue of H is provably above eps * lambda_max (up to round-off): then
// nothing is truncated by the eigenvalue threshold, the pseudo-inverse is
// the inverse and the square root is exact. The proof: H - sigma I has a
// Cholesky factorisation for sigma = eps * ||H||_F (>= eps * lambda_max) plus
// a round-off margin. False: the caller falls back to the eigendecomposition,
// which treats a rank-deficient (gauge) or nearly singular H as before.
template <typename Matrix>
bool CertifiedCholesky(const Matrix& H,
                       double eps,
                       Eigen::LLT<Matrix>* llt,
                       double norm = -1.0) {
  const Eigen::Index n = H.rows();
  if (n == 0) return false;
  if (norm < 0.0) norm = H.norm();
  if (!(norm > 0.0) || !std::isfinite(norm)) return false;
  const double sigma = ThresholdWithMargin(eps, n, norm);
  Matrix shifted = H;
  shifted.diagonal().array() -= sigma;
  llt->compute(shifted);
  if (llt->info() != Eigen::Success) return false;
  llt->compute(H);
  return llt->info() == Eigen::Success;
}

// Inverse of a small symmetric PSD block with the eigenvalue-threshold
// semantics of PseudoInverse (3x3 point blocks take the fixed-size path).
Eigen::MatrixXd SmallPseudoInverse(const Eigen::MatrixXd& H, double eps) {
  if (H.rows() == 3) {
    const Eigen::Matrix3d H3 = H;
    Eigen::LLT<Eigen::Matrix3d> llt;
    if (CertifiedCholesky(H3, eps, &llt)) {
      return llt.solve(Eigen::Matrix3d::Identity());
    }
    return PseudoInverse(H, eps);
  }
  Eigen::LLT<Eigen::MatrixXd> llt;
  if (CertifiedCholesky(H, eps, &llt)) {
    return llt.solve(Eigen::MatrixXd::Identity(H.rows(), H.cols()));
  }
  return PseudoInverse(H, eps);
}

// The square root of a rank-deficient symmetric PSD H whose deficiency is
// confined to a few directions (a gauge of one or two blocks): H is split,
// in the pivot order of a pivoted LDLT, into [A B; B^T C] with A certified
// above the threshold (CertifiedCholesky against eps * ||H||_F) and C (the
// pivots below 1e-6 of the largest and six more, at most kMaxTrailing
// dimensions); then
//   J = [L_A^T, L_A^{-1} B; 0, Sigma^{1/2} V^T],   S = C - B^T A^{-1} B,
// S = V Sigma V^T keeping the eigenvalues above eps * lambda_max(H). J^T J
// is H with the truncated part of S removed, as the eigen square root is H
// with the truncated part of H removed (both round-off-sized when the
// truncated eigenvalues are). r0 solves J^T r0 = g in least squares.
// False (use the eigendecomposition of H) if A cannot be certified or C is
// too large. On success, JtJ and Jtr0 are J^T J and J^T r0.
bool PartitionedSquareRoot(const Eigen::MatrixXd& H,
                           const Eigen::VectorXd& g,
                           double eps,
                           Eigen::MatrixXd* J,
                           Eigen::VectorXd* r0,
                           Eigen::MatrixXd* JtJ,
                           Eigen::VectorXd* Jtr0) {
  constexpr int kMaxTrailing = 24;
  const int n = static_cast<int>(H.rows());
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(H);
  Eigen::VectorXi idx = Eigen::VectorXi::LinSpaced(n, 0, n - 1);
  idx = ldlt.transpositionsP().transpose() * idx;
  const Eigen::VectorXd& D = ldlt.vectorD();
  const double dmax = D.cwiseAbs().maxCoeff();
  if (!(dmax > 0.0)) return false;
  int r = 0;
  while (r < n && D[r] > 1e-6 * dmax) ++r;
  if (r == n) return false;
  // Six more pivots than the small ones go to C too, so that the cut does
  // not fall between nearly equal pivots (A only has to be certified).
  r = std::max(1, r - 6);
  const int m = n - r;
  if (m > kMaxTrailing) return false;
  std::vector<int> ia(idx.data(), idx.data() + r);
  std::vector<int> ic(idx.data() + r, idx.data() + n);
  const double norm = H.norm();
  const Eigen::MatrixXd A = H(ia, ia);
  Eigen::LLT<Eigen::MatrixXd> llt;
  if (!CertifiedCholesky(A, eps, &llt, norm)) return false;
  Eigen::MatrixXd X = H(ia, ic);
  llt.matrixL().solveInPlace(X);  // L_A^{-1} B
  Eigen::VectorXd y = g(ia);
  llt.matrixL().solveInPlace(y);  // L_A^{-1} g_A
  Eigen::MatrixXd S = H(ic, ic);
  S.noalias() -= X.transpose() * X;
  S = (0.5 * (S + S.transpose())).eval();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(S);
  // lambda_max(H) by power iteration (a lower bound, accurate to far
  // better than the threshold needs), at least lambda_max(S).
  Eigen::VectorXd v =
      Eigen::VectorXd::Ones(n) / std::sqrt(static_cast<double>(n));
  double lmax = 0.0;
  for (int it = 0; it < 30; ++it) {
    const Eigen::VectorXd w = H * v;
    lmax = v.dot(w);
    const double wn = w.norm();
    if (!(wn > 0.0)) break;
    v = w / wn;
  }
  lmax = std::max(lmax, es.eigenvalues().maxCoeff());
  std::vector<int> keep;
  for (int i = 0; i < m; ++i) {
    if (es.eigenvalues()[i] > eps * lmax) keep.push_back(i);
  }
  const int k = static_cast<int>(keep.size());
  J->setZero(r + k, n);
  r0->resize(r + k);
  const Eigen::MatrixXd U = llt.matrixU();
  const Eigen::VectorXd h = g(ic) - X.transpose() * y;
  Eigen::MatrixXd T(k, m);
  for (int i = 0; i < k; ++i) {
    const double s = std::sqrt(es.eigenvalues()[keep[i]]);
    const auto u = es.eigenvectors().col(keep[i]);
    T.row(i) = s * u.transpose();
    (*r0)[r + i] = u.dot(h) / s;
  }
  r0->head(r) = y;
  for (int j = 0; j < r; ++j) J->col(ia[j]).head(r) = U.col(j);
  for (int j = 0; j < m; ++j) {
    J->col(ic[j]).head(r) = X.col(j);
    J->col(ic[j]).tail(k) = T.col(j);
  }
  // J^T J = H - (S - S_t) on C x C; J^T r0 = g with its C part
  // X^T y + V_t V_t^T h.
  Eigen::MatrixXd St = T.transpose() * T;
  *JtJ = H;
  Eigen::MatrixXd dC = S - St;
  for (int a = 0; a < m; ++a) {
    for (int b = 0; b < m; ++b) (*JtJ)(ic[a], ic[b]) -= dC(a, b);
  }
  *Jtr0 = g;
  Eigen::VectorXd proj = Eigen::VectorXd::Zero(m);
  for (int i = 0; i < k; ++i) {
    const auto u = es.eigenvectors().col(keep[i]);
    proj += u * u.dot(h);
  }
  for (int a = 0; a < m; ++a) (*Jtr0)[ic[a]] -= h[a] - proj[a];
  return true;
}

// The Schur complement of the leading dim_m block of the symmetric system
// (H, g) onto the rest: H* = H_KK - H_KM H_MM^+ H_MK, g* = g_K - H_KM H_MM^+
// g_M (symmetrised). H_MM by certified Cholesky, else (or in the reference
// mode) by its eigenvalue-thresholded pseudo-inverse.
void DenseSchurComplement(const Eigen::MatrixXd& H,
                          const Eigen::VectorXd& g,
                          int dim_m,
                          double eps,
                          bool reference,
                          Eigen::MatrixXd* Hs_out,
                          Eigen::VectorXd* gs_out) {
  const int dim_k = static_cast<int>(H.rows()) - dim_m;
  Eigen::MatrixXd& Hs = *Hs_out;
  Eigen::VectorXd& gs = *gs_out;
  // H_KK symmetrised, 0.5 (H_KK + H_KK^T), in one pass.
  auto symmetrised_kk = [&]() {
    Hs.resize(dim_k, dim_k);
    const auto Hkk = H.bottomRightCorner(dim_k, dim_k);
    for (int j = 0; j < dim_k; ++j) {
      Hs(j, j) = Hkk(j, j);
      for (int i = j + 1; i < dim_k; ++i)
        Hs(i, j) = Hs(j, i) = 0.5 * (Hkk(i, j) + Hkk(j, i));
    }
  };
  if (dim_m > 0) {
    const Eigen::MatrixXd Hmm =
        0.5 * (H.topLeftCorner(dim_m, dim_m) +
               H.topLeftCorner(dim_m, dim_m).transpose());
    const auto Hkm = H.bottomLeftCorner(dim_k, dim_m);
    Eigen::LLT<Eigen::MatrixXd> llt;
    if (!reference && CertifiedCholesky(Hmm, eps, &llt)) {
      // H_KM H_MM^{-1} H_MK = X^T X with X = L^{-1} H_MK.
      Eigen::MatrixXd X = Hkm.transpose();
      llt.matrixL().solveInPlace(X);
      Eigen::VectorXd y = g.head(dim_m);
      llt.matrixL().solveInPlace(y);
      // The symmetrised H_KK less X^T X, on its lower triangle (a rank
      // update), mirrored.
      symmetrised_kk();
      Hs.selfadjointView<Eigen::Lower>().rankUpdate(X.transpose(), -1.0);
      Hs.triangularView<Eigen::StrictlyUpper>() = Hs.transpose();
      gs = g.tail(dim_k);
      gs.noalias() -= X.transpose() * y;
      return;
    }
    const Eigen::MatrixXd Hmm_inv = PseudoInverse(Hmm, eps);
    Hs = H.bottomRightCorner(dim_k, dim_k) - Hkm * Hmm_inv * Hkm.transpose();
    gs = g.tail(dim_k) - Hkm * (Hmm_inv * g.head(dim_m));
    Hs = (0.5 * (Hs + Hs.transpose())).eval();
    return;
  }
  symmetrised_kk();
  gs = g.tail(dim_k);
}

}  // namespace

namespace internal {

bool TruncatedRoot(const Eigen::MatrixXd& A,
                   const Eigen::MatrixXd& B,
                   const Eigen::VectorXd& a,
                   double eps,
                   Eigen::MatrixXd* J,
                   Eigen::MatrixXd* Y,
                   Eigen::VectorXd* y,
                   Eigen::MatrixXd* JtJ,
                   double norm) {
  const Eigen::Index n = A.rows();
  if (norm < 0.0) norm = A.norm();
  if (n == 0 || !(norm > 0.0) || !std::isfinite(norm)) return false;
  const double tol = ThresholdWithMargin(eps, n, norm);
  Eigen::MatrixXd W = A;  // upper triangle: R rows, then the Schur rest
  std::vector<Eigen::Index> perm(n);
  for (Eigen::Index i = 0; i < n; ++i) perm[i] = i;
  Eigen::Index r = 0;
  for (; r < n; ++r) {
    Eigen::Index j;
    const double d = W.diagonal().tail(n - r).maxCoeff(&j);
    j += r;
    if (!(d > tol)) break;
    if (j != r) {
      W.row(r).swap(W.row(j));
      W.col(r).swap(W.col(j));
      std::swap(perm[r], perm[j]);
    }
    const double rkk = std::sqrt(W(r, r));
    W(r, r) = rkk;
    W.row(r).tail(n - r - 1) /= rkk;
    const Eigen::Index t = n - r - 1;
    W.bottomRightCorner(t, t).noalias() -=
        W.row(r).tail(t).transpose() * W.row(r).tail(t);
  }
  if (r == 0) return false;
  Eigen::MatrixXd R = W.topRows(r).triangularView<Eigen::Upper>();
  J->resize(r, n);
  Eigen::MatrixXd PB(n, B.cols());
  Eigen::VectorXd Pa(n);
  for (Eigen::Index c = 0; c < n; ++c) {
    J->col(perm[c]) = R.col(c);
    PB.row(c) = B.row(perm[c]);
    Pa[c] = a[perm[c]];
  }
  const auto R11t = R.leftCols(r).transpose().triangularView<Eigen::Lower>();
  *Y = R11t.solve(PB.topRows(r));
  *y = R11t.solve(Pa.head(r));
  Eigen::MatrixXd local_JtJ;
  Eigen::MatrixXd& JJ = JtJ != nullptr ? *JtJ : local_JtJ;
  JJ.noalias() = J->transpose() * *J;
  const double a_err = (A - JJ).norm();
  const double b_err = B.cols() > 0 ? (B - J->transpose() * *Y).norm() : 0.0;
  return a_err <= 1e-9 * norm && b_err <= 1e-9 * std::max(B.norm(), norm);
}

}  // namespace internal

namespace {

using internal::TruncatedRoot;

// The prior's square root of (H*, g*): H* = L L^T (J = L^T, r0 = L^{-1} g*)
// when it is provably above the eigenvalue threshold, else the partitioned
// root (PartitionedSquareRoot), else the truncated pivoted Cholesky root
// (TruncatedRoot, certified, with g* in its row space), else (or in the
// reference mode) H* = U S U^T truncated (J = S^{1/2} U^T,
// r0 = S^{-1/2} U^T g*). `path` names the one taken. All give the same
// J^T J and J^T r0, hence the same cost up to a constant. JtJ / Jtr0 are left
// empty on the eigen path. The eigenvalue range of H* is reported on the
// eigen path, and on the others only if report_eigenvalues (else 0).
void SquareRoot(const Eigen::MatrixXd& Hs,
                const Eigen::VectorXd& gs,
                double eps,
                bool reference,
                bool report_eigenvalues,
                Eigen::MatrixXd* J,
                Eigen::VectorXd* r0,
                Eigen::MatrixXd* JtJ,
                Eigen::VectorXd* Jtr0,
                double* min_eigenvalue,
                double* max_eigenvalue,
                const char** path) {
  auto eigenvalue_range = [&]() {
    *min_eigenvalue = *max_eigenvalue = 0.0;
    if (!report_eigenvalues) return;
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(
        Hs, Eigen::EigenvaluesOnly);
    *min_eigenvalue = es.eigenvalues().minCoeff();
    *max_eigenvalue = es.eigenvalues().maxCoeff();
  };
  Eigen::LLT<Eigen::MatrixXd> llt;
  if (!reference && CertifiedCholesky(Hs, eps, &llt)) {
    *J = llt.matrixU();
    *r0 = gs;
    llt.matrixL().solveInPlace(*r0);
    *JtJ = Hs;
    *Jtr0 = gs;
    eigenvalue_range();
    *path = "cholesky";
    return;
  }
  if (!reference && PartitionedSquareRoot(Hs, gs, eps, J, r0, JtJ, Jtr0)) {
    eigenvalue_range();
    *path = "partitioned";
    return;
  }
  if (!reference) {
    // The truncated pivoted Cholesky root (TruncatedRoot), certified, with
    // g* in its row space.
    Eigen::MatrixXd unused_Y;
    if (TruncatedRoot(Hs,
                      Eigen::MatrixXd(Hs.rows(), 0),
                      gs,
                      eps,
                      J,
                      &unused_Y,
                      r0,
                      JtJ)) {
      Eigen::VectorXd Jtr = J->transpose() * *r0;
      if ((Jtr - gs).norm() <= 1e-9 * gs.norm()) {
        *Jtr0 = std::move(Jtr);
        eigenvalue_range();
        *path = "truncated";
        return;
      }
    }
    JtJ->resize(0, 0);
  }
  *path = "eigen";
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Hs);
  const Eigen::VectorXd& l = es.eigenvalues();
  *min_eigenvalue = l.minCoeff();
  *max_eigenvalue = l.maxCoeff();
  std::vector<int> keep;
  for (int i = 0; i < l.size(); ++i) {
    if (*max_eigenvalue > 0.0 && l[i] > eps * *max_eigenvalue) {
      keep.push_back(i);
    }
  }
  J->resize(keep.size(), Hs.rows());
  r0->resize(keep.size());
  for (size_t row = 0; row < keep.size(); ++row) {
    const double sq = std::sqrt(l[keep[row]]);
    const auto u = es.eigenvectors().col(keep[row]);
    J->row(row) = sq * u.transpose();
    (*r0)[row] = u.dot(gs) / sq;
  }
}

// ||r0||^2 of SquareRoot(Hs, gs, eps), i.e. gs^T Hs^+ gs with the
// thresholded pseudo-inverse, without forming a root (issue #8: a merged
// group's cost constant, MergeSharedBlocks). When Hs is certified above the
// threshold (H - sigma I = L_s L_s^T, CertifiedCholesky's first
// factorisation) the root's ||L^{-1} gs||^2 = gs^T Hs^{-1} gs, computed
// here by iterative refinement of Hs x = gs with L_s: x <- x + (L_s
// L_s^T)^{-1} (gs - Hs x) contracts by sigma / (lambda_min - sigma) per
// sweep, and the sweeps stop once the residual is at round-off. One
// factorisation instead of CertifiedCholesky's two and no copy of the root;
// otherwise (not certified, or the refinement does not settle in a few
// sweeps) SquareRoot itself.
double SquareRootConstant(const Eigen::MatrixXd& Hs,
                          const Eigen::VectorXd& gs,
                          double eps) {
  const Eigen::Index n = Hs.rows();
  const double norm = Hs.norm();
  if (n > 0 && norm > 0.0 && std::isfinite(norm)) {
    const double sigma = ThresholdWithMargin(eps, n, norm);
    Eigen::MatrixXd shifted = Hs;
    shifted.diagonal().array() -= sigma;
    const Eigen::LLT<Eigen::MatrixXd> llt(shifted);
    if (llt.info() == Eigen::Success) {
      Eigen::VectorXd x = llt.solve(gs);
      const double tolerance = 64.0 * static_cast<double>(n) *
                               std::numeric_limits<double>::epsilon() *
                               (norm * x.norm() + gs.norm());
      for (int sweep = 0; sweep < 8; ++sweep) {
        const Eigen::VectorXd residual = gs - Hs * x;
        if (!residual.allFinite()) break;
        if (residual.norm() <= tolerance) return gs.dot(x);
        x += llt.solve(residual);
      }
    }
  }
  Eigen::MatrixXd J, JtJ;
  Eigen::VectorXd r0, Jtr0;
  double unused_min, unused_max;
  const char* unused_path;
  SquareRoot(Hs,
             gs,
             eps,
             /*reference=*/false,
             /*report_eigenvalues=*/false,
             &J,
             &r0,
             &JtJ,
             &Jtr0,
             &unused_min,
             &unused_max,
             &unused_path);
  return r0.squaredNorm();
}

}  // namespace

MarginalPriorFactor::MarginalPriorFactor(std::vector<BlockSpec> blocks,
                                         Eigen::MatrixXd J,
                                         Eigen::VectorXd r0,
                                         bool reference_jacobians,
                                         Eigen::MatrixXd JtJ,
                                         Eigen::VectorXd Jtr0)
    : blocks_(std::move(blocks)),
      J_(std::move(J)),
      r0_(std::move(r0)),
      JtJ_(std::move(JtJ)),
      Jtr0_(std::move(Jtr0)),
      reference_jacobians_(reference_jacobians) {
  int offset = 0;
  for (const BlockSpec& b : blocks_) {
    mutable_parameter_block_sizes()->push_back(b.size);
    tangent_offsets_.push_back(offset);
    offset += b.tangent_size;
    Kind kind = Kind::kGeneric;
    if (b.manifold == nullptr) {
      kind = Kind::kEuclidean;
    } else if (dynamic_cast<const SE3Manifold*>(b.manifold) != nullptr &&
               b.size == kPoseSize && b.tangent_size == kPoseTangentSize) {
      kind = Kind::kSE3;
    }
    kinds_.push_back(kind);
  }
  set_num_residuals(static_cast<int>(r0_.size()));
  // A Cholesky square root is upper triangular (the rows a shared-block
  // merge keeps, MergeSharedBlocks, are upper trapezoidal, and its constant
  // row is zero): block i's columns are zero below row offset_i + tangent_i,
  // so those Jacobian rows are written as zeros instead of multiplied.
  J_rows_ = J_;
  upper_triangular_ = J_.rows() > 0 && J_.cols() > 0;
  for (Eigen::Index c = 0; c < J_.cols() && upper_triangular_; ++c) {
    for (Eigen::Index r = c + 1; r < J_.rows(); ++r) {
      if (J_(r, c) != 0.0) {
        upper_triangular_ = false;
        break;
      }
    }
  }
}

bool MarginalPriorFactor::Evaluate(double const* const* parameters,
                                   double* residuals,
                                   double** jacobians) const {
  if (reference_jacobians_) {
    return EvaluateReference(parameters, residuals, jacobians);
  }
  return Compute(parameters, residuals, jacobians, /*tangent=*/false);
}

bool MarginalPriorFactor::EvaluateTangent(double const* const* parameters,
                                          double* residuals,
                                          double** jacobians) const {
  if (!reference_jacobians_ || jacobians == nullptr) {
    return Compute(parameters, residuals, jacobians, /*tangent=*/true);
  }
  // The reference mode: its ambient Jacobians times each manifold's
  // PlusJacobian (what Ceres does with them).
  const int n = static_cast<int>(blocks_.size());
  const int rows = num_residuals();
  std::vector<MatrixRM> ambient(n);
  std::vector<double*> ptrs(n, nullptr);
  for (int i = 0; i < n; ++i) {
    if (jacobians[i] == nullptr) continue;
    ambient[i].resize(rows, blocks_[i].size);
    ptrs[i] = ambient[i].data();
  }
  if (!EvaluateReference(parameters, residuals, ptrs.data())) return false;
  for (int i = 0; i < n; ++i) {
    if (jacobians[i] == nullptr) continue;
    const BlockSpec& b = blocks_[i];
    Eigen::Map<MatrixRM> out(jacobians[i], rows, b.tangent_size);
    if (b.manifold == nullptr) {
      out = ambient[i];
      continue;
    }
    MatrixRM plus(b.size, b.tangent_size);
    if (!b.manifold->PlusJacobian(parameters[i], plus.data())) return false;
    out.noalias() = ambient[i] * plus;
  }
  return true;
}

bool MarginalPriorFactor::Compute(double const* const* parameters,
                                  double* residuals,
                                  double** jacobians,
                                  bool tangent) const {
  const int n = static_cast<int>(blocks_.size());
  const Eigen::Index dim = J_.cols();
  // The stacked tangent error, on the stack for the usual sizes.
  constexpr int kStackDim = 512;
  double stack_dx[kStackDim];
  std::vector<double> heap_dx;
  double* dx_data = stack_dx;
  if (dim > kStackDim) {
    heap_dx.resize(dim);
    dx_data = heap_dx.data();
  }
  Eigen::Map<Eigen::VectorXd> dx(dx_data, dim);
  for (int i = 0; i < n; ++i) {
    const BlockSpec& b = blocks_[i];
    double* out = dx_data + tangent_offsets_[i];
    if (kinds_[i] == Kind::kEuclidean) {
      for (int k = 0; k < b.size; ++k) out[k] = parameters[i][k] - b.x0[k];
    } else if (!b.manifold->Minus(parameters[i], b.x0.data(), out)) {
      return false;
    }
  }
  Eigen::Map<Eigen::VectorXd> res(residuals, num_residuals());
  if (upper_triangular_) {
    // Rows below min(rows, cols) are zero; the square top-left part is
    // triangular, the columns right of it dense.
    const Eigen::Index rows = J_.rows();
    const Eigen::Index sq = std::min(rows, dim);
    res.head(sq).noalias() =
        J_.topLeftCorner(sq, sq).triangularView<Eigen::Upper>() * dx.head(sq);
    if (dim > sq) {
      res.head(sq).noalias() +=
          J_.topRightCorner(sq, dim - sq) * dx.tail(dim - sq);
    }
    res.tail(rows - sq).setZero();
  } else {
    res.noalias() = J_ * dx;
  }
  res += r0_;
  if (jacobians == nullptr) return true;
  const Eigen::Index rows = num_residuals();
  for (int i = 0; i < n; ++i) {
    if (jacobians[i] == nullptr) continue;
    const BlockSpec& b = blocks_[i];
    const int c0 = tangent_offsets_[i];
    const int t = b.tangent_size;
    const Eigen::Index nz =
        upper_triangular_ ? std::min<Eigen::Index>(rows, c0 + t) : rows;
    Eigen::Map<MatrixRM> out(jacobians[i], rows, tangent ? t : b.size);
    if (nz < rows) out.bottomRows(rows - nz).setZero();
    const auto Ji = J_.block(0, c0, nz, t);
    switch (kinds_[i]) {
      case Kind::kEuclidean:
        out.topRows(nz) = Ji;
        break;
      case Kind::kSE3: {
        // d Minus(x [+] d, x0) / d d = Jr^{-1}(Minus(x, x0)), in closed form.
        // (Coefficient-based products over J's rows with the 6 columns
        // fixed: Eigen's general product, which it picks for dynamic
        // blocks, spent more on blocking and packing than on the nz x 6 x 6
        // products.)
        const Eigen::Map<
            const Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>,
            0,
            Eigen::OuterStride<>>
            Ji6(J_rows_.data() + c0, nz, 6, Eigen::OuterStride<>(dim));
        if (tangent) {
          const Eigen::Matrix<double, 6, 6, Eigen::RowMajor> A =
              SE3RightJacobianInverse(Eigen::Map<const Vector6d>(dx_data + c0));
          out.topRows(nz).noalias() = Ji6.lazyProduct(A);
          break;
        }
        Eigen::Matrix<double, 6, 7, Eigen::RowMajor> minus_jac;
        if (!b.manifold->MinusJacobian(parameters[i], minus_jac.data())) {
          return false;
        }
        const Eigen::Matrix<double, 6, 7, Eigen::RowMajor> AM =
            SE3RightJacobianInverse(Eigen::Map<const Vector6d>(dx_data + c0)) *
            minus_jac;
        out.topRows(nz).noalias() = Ji6.lazyProduct(AM);
        break;
      }
      case Kind::kGeneric: {
        if (tangent) {
          out.topRows(nz).noalias() =
              Ji * MinusOfPlusJacobian(b, parameters[i]);
          break;
        }
        MatrixRM minus_jac(t, b.size);
        if (!b.manifold->MinusJacobian(parameters[i], minus_jac.data())) {
          return false;
        }
        out.topRows(nz).noalias() =
            Ji * (MinusOfPlusJacobian(b, parameters[i]) * minus_jac);
        break;
      }
    }
  }
  return true;
}

bool MarginalPriorFactor::TangentNormalEquations(
    double const* const* parameters,
    Eigen::MatrixXd* H,
    Eigen::VectorXd* g) const {
  if (!has_normal_equations()) return false;
  const int n = static_cast<int>(blocks_.size());
  for (int i = 0; i < n; ++i) {
    if (kinds_[i] == Kind::kGeneric) return false;
  }
  Eigen::VectorXd dx(J_.cols());
  for (int i = 0; i < n; ++i) {
    const BlockSpec& b = blocks_[i];
    double* out = dx.data() + tangent_offsets_[i];
    if (kinds_[i] == Kind::kEuclidean) {
      for (int k = 0; k < b.size; ++k) out[k] = parameters[i][k] - b.x0[k];
    } else if (!b.manifold->Minus(parameters[i], b.x0.data(), out)) {
      return false;
    }
  }
  // J^T r(x) = J^T r0 + J^T J dx; the tangent Jacobian is J D with
  // D = blockdiag(Jr^{-1}(dx_i)) (I for Euclidean blocks). H = D^T J^T J D
  // block by block, A_a^T (J^T J)_ab A_b for b <= a, mirrored (J^T J is
  // symmetric): half the products of scaling all of its rows and columns.
  g->noalias() = JtJ_ * dx;
  *g += Jtr0_;
  std::vector<Matrix6d> A(n);
  for (int i = 0; i < n; ++i) {
    if (kinds_[i] != Kind::kSE3) continue;
    const int c = tangent_offsets_[i];
    A[i] = SE3RightJacobianInverse(Eigen::Map<const Vector6d>(dx.data() + c));
    g->segment<6>(c) = (A[i].transpose() * g->segment<6>(c)).eval();
  }
  const Eigen::Index dim = JtJ_.rows();
  H->resize(dim, dim);
  for (int a = 0; a < n; ++a) {
    const int ca = tangent_offsets_[a];
    const int ta = blocks_[a].tangent_size;
    const bool sa = kinds_[a] == Kind::kSE3;
    for (int b = 0; b <= a; ++b) {
      const int cb = tangent_offsets_[b];
      const int tb = blocks_[b].tangent_size;
      const bool sb = kinds_[b] == Kind::kSE3;
      auto out = H->block(ca, cb, ta, tb);
      const auto in = JtJ_.block(ca, cb, ta, tb);
      if (sa && sb) {
        out.noalias() = A[a].transpose() * (in.topLeftCorner<6, 6>() * A[b]);
      } else if (sa) {
        out.noalias() = A[a].transpose() * in;
      } else if (sb) {
        out.noalias() = in * A[b];
      } else {
        out = in;
      }
      if (b != a) H->block(cb, ca, tb, ta) = out.transpose();
    }
  }
  return true;
}

bool MarginalPriorFactor::EvaluateReference(double const* const* parameters,
                                            double* residuals,
                                            double** jacobians) const {
  const int n = static_cast<int>(blocks_.size());
  Eigen::VectorXd dx(J_.cols());
  for (int i = 0; i < n; ++i) {
    const BlockSpec& b = blocks_[i];
    double* out = dx.data() + tangent_offsets_[i];
    if (b.manifold == nullptr) {
      for (int k = 0; k < b.size; ++k) out[k] = parameters[i][k] - b.x0[k];
    } else if (!b.manifold->Minus(parameters[i], b.x0.data(), out)) {
      return false;
    }
  }
  Eigen::Map<Eigen::VectorXd>(residuals, num_residuals()) = r0_ + J_ * dx;
  if (jacobians == nullptr) return true;
  for (int i = 0; i < n; ++i) {
    if (jacobians[i] == nullptr) continue;
    const BlockSpec& b = blocks_[i];
    Eigen::Map<MatrixRM> out(jacobians[i], num_residuals(), b.size);
    const Eigen::MatrixXd Ji =
        J_.middleCols(tangent_offsets_[i], b.tangent_size);
    if (b.manifold == nullptr) {
      out = Ji;
      continue;
    }
    MatrixRM minus_jac(b.tangent_size, b.size);
    if (!b.manifold->MinusJacobian(parameters[i], minus_jac.data())) {
      return false;
    }
    out = Ji * MinusOfPlusJacobian(b, parameters[i]) * minus_jac;
  }
  return true;
}

struct Marginalizer::Prior {
  std::vector<Key> kept;  // the prior's blocks, in order
  std::vector<MarginalPriorFactor::BlockSpec> specs;
  Eigen::MatrixXd J;
  Eigen::VectorXd r0;
  // J^T J and J^T r0 (= H*, g* to round-off) on the Cholesky path.
  Eigen::MatrixXd JtJ;
  Eigen::VectorXd Jtr0;
  // False: J and r0 are not computed yet (ComputePrior's factor = false);
  // JtJ, Jtr0 are H*, g*.
  bool factored = true;
  bool empty() const { return factored ? r0.size() == 0 : JtJ.size() == 0; }
};

bool Marginalizer::ComputePrior(
    const std::set<Key>& marg,
    const std::vector<ceres::ResidualBlockId>& blanket,
    const std::map<ceres::ResidualBlockId, double>& weights,
    const std::vector<Substitution>& substitutions,
    const Window& window,
    Prior* prior,
    Report* report,
    std::string* error,
    const Dense* extra,
    double weight,
    Dense* reduced,
    bool factor) const {
  Report& rep = *report;
  if (extra != nullptr && !(weight > 0.0)) extra = nullptr;
  const double eps = options_.relative_eigenvalue_threshold;
  const bool reference = options_.reference_factorizations;

  // Every block involved gets a local index; the window is looked up once
  // per block, not once per factor and use.
  struct Local {
    Key key;
    const BlockInfo* info = nullptr;
    bool constant = false;
    bool marg = false;
    bool extra = false;
    bool independent = false;
    bool blocked = false;
    bool kept = false;
    int offset = -1;           // into the reduced system [M \ E, K]
    std::vector<int> factors;  // blanket indices whose linearisation uses it
  };
  std::vector<Local> locals;
  std::unordered_map<Key, int, KeyHash> index;  // lookups only
  auto local_of = [&](const Key& key) {
    auto [it, inserted] = index.emplace(key, static_cast<int>(locals.size()));
    if (inserted) {
      Local l;
      l.key = key;
      l.info = window.Find(key);
      l.constant = window.IsConstant(key);
      l.marg = marg.count(key) > 0;
      locals.push_back(std::move(l));
    }
    return it->second;
  };
  for (const Key& key : marg) local_of(key);
  if (extra != nullptr) {
    for (const Key& key : extra->keys) locals[local_of(key)].extra = true;
  }
  std::vector<std::pair<int, const Substitution*>> substituted;  // by from
  for (const Substitution& s : substitutions) {
    const int from = local_of(s.from);
    local_of(s.to);
    auto it = std::find_if(substituted.begin(),
                           substituted.end(),
                           [&](const auto& p) { return p.first == from; });
    if (it == substituted.end()) {
      substituted.emplace_back(from, &s);
    } else {
      it->second = &s;  // the last one wins, as with a map
    }
  }
  auto substitution_of = [&](int l) -> const Substitution* {
    for (const auto& [from, s] : substituted) {
      if (from == l) return s;
    }
    return nullptr;
  };

  // Per blanket factor: its raw blocks, and the blocks its linearisation is
  // over (its keys with the substituted ones replaced, constant blocks left
  // out, without repeats). raw_to[b] is the effective position of raw block
  // b (-1: constant or substituted onto a constant block).
  struct FactorLin {
    const FactorInfo* info = nullptr;
    int rows = 0;
    double scale = 1.0;
    bool substitutes = false;
    std::vector<int> raw;        // local index per raw key
    std::vector<int> raw_to;     // effective position per raw key
    std::vector<int> effective;  // local indices
    bool with_independent = false;
    // A marginal prior linearised through its normal equations
    // (TangentNormalEquations) instead of its Jacobian.
    const MarginalPriorFactor* prior = nullptr;
  };
  const ceres::Problem& problem = window.problem();
  std::vector<FactorLin> fl(blanket.size());
  for (size_t f = 0; f < blanket.size(); ++f) {
    const ceres::ResidualBlockId id = blanket[f];
    FactorLin& lin = fl[f];
    lin.info = window.Factor(id);
    lin.rows = problem.GetCostFunctionForResidualBlock(id)->num_residuals();
    auto w = weights.find(id);
    lin.scale = w == weights.end() ? 1.0 : std::sqrt(w->second);
    if (!reference && problem.GetLossFunctionForResidualBlock(id) == nullptr) {
      lin.prior = dynamic_cast<const MarginalPriorFactor*>(
          problem.GetCostFunctionForResidualBlock(id));
      if (lin.prior != nullptr && !lin.prior->has_normal_equations())
        lin.prior = nullptr;
    }
    lin.raw.reserve(lin.info->keys.size());
    lin.raw_to.reserve(lin.info->keys.size());
    lin.effective.reserve(lin.info->keys.size());
    for (const Key& key : lin.info->keys) {
      const int raw = local_of(key);
      const Substitution* s = substitution_of(raw);
      const int k = s == nullptr ? raw : local_of(s->to);
      lin.raw.push_back(raw);
      if (s != nullptr) lin.substitutes = true;
      if (locals[k].constant || locals[raw].constant) {
        lin.raw_to.push_back(-1);
        continue;
      }
      auto e = std::find(lin.effective.begin(), lin.effective.end(), k);
      if (e == lin.effective.end()) {
        lin.raw_to.push_back(static_cast<int>(lin.effective.size()));
        lin.effective.push_back(k);
        locals[k].factors.push_back(static_cast<int>(f));
      } else {
        lin.raw_to.push_back(static_cast<int>(e - lin.effective.begin()));
        lin.substitutes = true;  // two raw blocks onto one: accumulate
      }
    }
  }
  for (FactorLin& lin : fl) {
    // Only a prior whose blocks are all its own effective blocks, in order.
    if (lin.prior == nullptr) continue;
    bool plain = !lin.substitutes && lin.effective.size() == lin.raw.size();
    for (size_t b = 0; plain && b < lin.raw.size(); ++b) {
      plain = lin.raw_to[b] == static_cast<int>(b);
    }
    if (!plain) lin.prior = nullptr;
  }

  // Blocks of M that no blanket factor couples to each other (typically the
  // points) are eliminated first, one at a time, as in a Schur-complement
  // solver: H_RR -= H_Re H_ee^+ H_eR. The rest of M (poses, motions) is then
  // eliminated densely. Both steps together are the Schur complement of M.
  std::vector<int> order_m, order_k, independent;
  {
    // Greedy independent set, smallest blocks first (marg is in key order).
    std::vector<int> candidates;
    for (const Key& key : marg) {
      const int l = index.at(key);
      if (locals[l].constant) continue;
      // A block of the dense extra term is coupled to all of its others.
      if (locals[l].extra) {
        order_m.push_back(l);
        continue;
      }
      candidates.push_back(l);
    }
    std::stable_sort(candidates.begin(), candidates.end(), [&](int x, int y) {
      return locals[x].info->tangent_size < locals[y].info->tangent_size;
    });
    for (int l : candidates) {
      if (locals[l].blocked) {
        order_m.push_back(l);
        continue;
      }
      locals[l].independent = true;
      independent.push_back(l);
      for (int f : locals[l].factors) {
        for (int other : fl[f].effective) {
          if (other != l && locals[other].marg) locals[other].blocked = true;
        }
      }
    }
  }
  // (independent in key order, as the std::set it replaces.)
  std::sort(independent.begin(), independent.end(), [&](int x, int y) {
    return locals[x].key < locals[y].key;
  });
  for (const FactorLin& lin : fl) {
    for (int l : lin.effective) {
      if (!locals[l].marg && !locals[l].kept) {
        locals[l].kept = true;
        order_k.push_back(l);
      }
    }
  }
  if (extra != nullptr) {
    std::vector<Key> sorted(extra->keys.begin(), extra->keys.end());
    std::sort(sorted.begin(), sorted.end());
    for (const Key& key : sorted) {
      const int l = index.at(key);
      if (!locals[l].marg && !locals[l].kept) {
        locals[l].kept = true;
        order_k.push_back(l);
      }
    }
  }
  auto by_key = [&](int x, int y) { return locals[x].key < locals[y].key; };
  std::sort(order_m.begin(), order_m.end(), by_key);
  std::sort(order_k.begin(), order_k.end(), by_key);
  int dim = 0;
  for (int l : order_m) {
    locals[l].offset = dim;
    dim += locals[l].info->tangent_size;
  }
  const int dim_m = dim;
  for (int l : order_k) {
    locals[l].offset = dim;
    dim += locals[l].info->tangent_size;
  }
  const int dim_k = dim - dim_m;
  int dim_e = 0;
  for (int l : independent) dim_e += locals[l].info->tangent_size;
  for (int l : independent) {
    for (int f : locals[l].factors) fl[f].with_independent = true;
  }

  // Linearise one factor: residual and tangent Jacobians over its effective
  // blocks (a substituted block's columns mapped through A). The buffers are
  // reused across factors.
  std::vector<MatrixRM> raw_jac;
  std::vector<MatrixRM> sub_jac;
  std::vector<double*> ptrs;
  Eigen::VectorXd r;
  std::vector<const MatrixRM*> J;  // per effective block, nullptr if none
  // A prior's normal equations over its blocks (normal = true), with the
  // column of each effective block; J then only marks the blocks present.
  bool normal = false;
  Eigen::MatrixXd Hn;
  Eigen::VectorXd gn;
  std::vector<int> ncol;
  std::vector<const double*> nparams;
  auto linearize = [&](int f) {
    const FactorLin& lin = fl[f];
    normal = false;
    if (lin.prior != nullptr) {
      nparams.clear();
      ncol.clear();
      int col = 0;
      for (int l : lin.raw) {
        nparams.push_back(locals[l].info->data);
        ncol.push_back(col);
        col += locals[l].info->tangent_size;
      }
      if (lin.prior->TangentNormalEquations(nparams.data(), &Hn, &gn)) {
        if (lin.scale != 1.0) {
          Hn *= lin.scale * lin.scale;
          gn *= lin.scale * lin.scale;
        }
        normal = true;
        // Any non-null marker: the blocks are all present.
        if (raw_jac.empty()) raw_jac.resize(1);
        J.assign(lin.effective.size(), &raw_jac[0]);
        return true;
      }
    }
    const size_t nraw = lin.raw.size();
    if (raw_jac.size() < nraw) raw_jac.resize(nraw);
    ptrs.assign(nraw, nullptr);
    for (size_t b = 0; b < nraw; ++b) {
      const Local& l = locals[lin.raw[b]];
      if (l.constant) continue;
      raw_jac[b].resize(lin.rows, l.info->tangent_size);
      ptrs[b] = raw_jac[b].data();
    }
    r.resize(lin.rows);
    double cost = 0.0;
    if (!problem.EvaluateResidualBlock(blanket[f],
                                       /*apply_loss_function=*/true,
                                       &cost,
                                       r.data(),
                                       ptrs.data())) {
      return false;
    }
    if (lin.scale != 1.0) r *= lin.scale;
    J.assign(lin.effective.size(), nullptr);
    if (!lin.substitutes) {
      for (size_t b = 0; b < nraw; ++b) {
        if (ptrs[b] == nullptr || lin.raw_to[b] < 0) continue;
        if (lin.scale != 1.0) raw_jac[b] *= lin.scale;
        J[lin.raw_to[b]] = &raw_jac[b];
      }
      return true;
    }
    if (sub_jac.size() < lin.effective.size())
      sub_jac.resize(lin.effective.size());
    for (size_t b = 0; b < nraw; ++b) {
      if (ptrs[b] == nullptr) continue;
      if (lin.scale != 1.0) raw_jac[b] *= lin.scale;
      const int e = lin.raw_to[b];
      if (e < 0) continue;  // substituted onto a constant block
      const Substitution* s = substitution_of(lin.raw[b]);
      MatrixRM& out = sub_jac[e];
      if (J[e] == nullptr) {
        out = s == nullptr ? raw_jac[b] : MatrixRM(raw_jac[b] * s->A);
        J[e] = &out;
      } else if (s == nullptr) {
        out += raw_jac[b];
      } else {
        out.noalias() += raw_jac[b] * s->A;
      }
    }
    return true;
  };

  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(dim, dim);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(dim);
  // Blocks at consecutive offsets of H, rows [row, row + size) of a stacked
  // matrix.
  struct Run {
    int offset = 0;
    int row = 0;
    int size = 0;
  };
  // Adds J_a^T J_b and J_a^T r of the linearised factor f to H and g for
  // its effective blocks a, b other than `skip`: directly for one block;
  // for more (a prior over many blocks) as one product J_f^T J_f of the
  // blocks stacked in offset order, added run by run.
  Eigen::MatrixXd Jf, Hf;
  Eigen::VectorXd gf;
  std::vector<std::pair<int, int>> stacked;  // (offset, effective position)
  std::vector<Run> fruns;
  auto add_to_system = [&](int f, int skip) {
    const std::vector<int>& keys = fl[f].effective;
    const int n = static_cast<int>(keys.size());
    if (normal) {
      for (int a = 0; a < n; ++a) {
        if (a == skip) continue;
        const int oa = locals[keys[a]].offset;
        const int ta = locals[keys[a]].info->tangent_size;
        g.segment(oa, ta) += gn.segment(ncol[a], ta);
        for (int b = 0; b < n; ++b) {
          if (b == skip) continue;
          H.block(oa,
                  locals[keys[b]].offset,
                  ta,
                  locals[keys[b]].info->tangent_size) +=
              Hn.block(
                  ncol[a], ncol[b], ta, locals[keys[b]].info->tangent_size);
        }
      }
      return;
    }
    int nblocks = 0;
    for (int a = 0; a < n; ++a) nblocks += a != skip && J[a] != nullptr;
    if (nblocks <= 1) {
      for (int a = 0; a < n; ++a) {
        if (a == skip || J[a] == nullptr) continue;
        const int oa = locals[keys[a]].offset;
        const MatrixRM& Ja = *J[a];
        if (Ja.rows() == 3 && Ja.cols() == 6) {
          // A point observation's pose block (the usual case): fixed size.
          const Eigen::Map<const Eigen::Matrix<double, 3, 6, Eigen::RowMajor>>
              J6(Ja.data());
          const Eigen::Map<const Eigen::Vector3d> r3(r.data());
          g.segment<6>(oa).noalias() += J6.transpose() * r3;
          H.block<6, 6>(oa, oa).noalias() += J6.transpose() * J6;
          continue;
        }
        g.segment(oa, Ja.cols()).noalias() += Ja.transpose() * r;
        for (int b = 0; b < n; ++b) {
          if (b == skip || J[b] == nullptr) continue;
          H.block(oa, locals[keys[b]].offset, Ja.cols(), J[b]->cols())
              .noalias() += Ja.transpose() * *J[b];
        }
      }
      return;
    }
    stacked.clear();
    int cols = 0;
    for (int a = 0; a < n; ++a) {
      if (a == skip || J[a] == nullptr) continue;
      stacked.emplace_back(locals[keys[a]].offset, a);
      cols += static_cast<int>(J[a]->cols());
    }
    std::sort(stacked.begin(), stacked.end());
    Jf.resize(r.size(), cols);
    fruns.clear();
    int col = 0;
    for (const auto& [offset, a] : stacked) {
      const int ta = static_cast<int>(J[a]->cols());
      Jf.middleCols(col, ta) = *J[a];
      if (!fruns.empty() && fruns.back().offset + fruns.back().size == offset) {
        fruns.back().size += ta;
      } else {
        fruns.push_back(Run{offset, col, ta});
      }
      col += ta;
    }
    Hf.noalias() = Jf.transpose() * Jf;
    gf.noalias() = Jf.transpose() * r;
    for (const Run& a : fruns) {
      g.segment(a.offset, a.size) += gf.segment(a.row, a.size);
      for (const Run& b : fruns) {
        H.block(a.offset, b.offset, a.size, b.size) +=
            Hf.block(a.row, b.row, a.size, b.size);
      }
    }
  };
  if (extra != nullptr) {
    std::vector<int> eo;  // offsets of the extra term's blocks
    for (const Key& key : extra->keys)
      eo.push_back(locals[index.at(key)].offset);
    int ra = 0;
    for (size_t a = 0; a < extra->keys.size(); ++a) {
      const int ta = window.Find(extra->keys[a])->tangent_size;
      g.segment(eo[a], ta) += weight * extra->g.segment(ra, ta);
      int rb = 0;
      for (size_t b = 0; b < extra->keys.size(); ++b) {
        const int tb = window.Find(extra->keys[b])->tangent_size;
        H.block(eo[a], eo[b], ta, tb) +=
            weight * extra->H.block(ra, rb, ta, tb);
        rb += tb;
      }
      ra += ta;
    }
  }
  for (size_t f = 0; f < blanket.size(); ++f) {
    if (fl[f].with_independent) continue;
    if (!linearize(static_cast<int>(f))) {
      if (error) *error = "marginalize: a blanket factor failed to evaluate";
      return false;
    }
    add_to_system(static_cast<int>(f), -1);
  }
  // The other blocks r of the current independent block e: H_{r e} is
  // accumulated in rows [row, row + size) of C.
  struct Coupling {
    int local = -1;
    int row = 0;
    int offset = 0;
    int size = 0;
  };
  std::vector<Coupling> couplings;
  int D = 0;              // rows of C in use
  std::vector<Run> runs;  // of the sorted C
  Eigen::MatrixXd C, Cs, M, P;
  Eigen::VectorXd Cg;

  // Options::batched_point_elimination: H_Re H_ee^+ H_eR = X X^T with
  // X = H_Re F, F F^T = H_ee^+ (F = L^{-T} for H_ee = L L^T certified, else
  // from the thresholded eigendecomposition). The columns X of many
  // independent blocks are stacked side by side in W, rows compacted to the
  // blocks they couple to, and subtracted as one symmetric rank update
  // H_RR -= W W^T per batch instead of one dense product per block; g_R -=
  // X (F^T g_e) directly.
  const bool batched = !reference && options_.batched_point_elimination;
  constexpr int kBatchColumns = 192;
  Eigen::MatrixXd W, T;
  std::vector<int> batch_blocks;  // locals with rows in W, in order
  std::vector<int> batch_row;     // per local: first row in W, or -1
  std::vector<int> slot;          // per local: coupling index, or -1
  int batch_rows = 0, batch_cols = 0;
  Eigen::MatrixXd Hee_b, Xt, Fe;
  Eigen::VectorXd ge_b, ye;
  if (batched) batch_row.assign(locals.size(), -1);
  auto flush_batch = [&]() {
    if (batch_cols > 0) {
      T.setZero(batch_rows, batch_rows);
      T.selfadjointView<Eigen::Lower>().rankUpdate(
          W.topLeftCorner(batch_rows, batch_cols));
      for (int a : batch_blocks) {
        const int oa = locals[a].offset;
        const int ra = batch_row[a];
        const int ta = locals[a].info->tangent_size;
        for (int b : batch_blocks) {
          const int ob = locals[b].offset;
          const int rb = batch_row[b];
          const int tb = locals[b].info->tangent_size;
          if (ra > rb) {
            H.block(oa, ob, ta, tb) -= T.block(ra, rb, ta, tb);
          } else if (ra < rb) {
            H.block(oa, ob, ta, tb) -= T.block(rb, ra, tb, ta).transpose();
          } else {
            H.block(oa, oa, ta, ta) -=
                T.block(ra, ra, ta, ta).selfadjointView<Eigen::Lower>();
          }
        }
      }
      W.topLeftCorner(batch_rows, batch_cols).setZero();
    }
    for (int a : batch_blocks) batch_row[a] = -1;
    batch_blocks.clear();
    batch_rows = batch_cols = 0;
  };
  // Linearises the factors of independent block e and accumulates H_ee,
  // g_e and the couplings H_{r e} (rows of C, in first-seen order; also
  // adds the factors' other terms to H, g). False if a factor fails.
  slot.assign(locals.size(), -1);
  auto gather = [&](int e, Eigen::MatrixXd* Hee, Eigen::VectorXd* ge) {
    const int te = locals[e].info->tangent_size;
    Hee->setZero(te, te);
    ge->setZero(te);
    int bound = 0;  // rows of C needed at most
    for (int f : locals[e].factors) {
      for (int l : fl[f].effective) {
        if (l != e) bound += locals[l].info->tangent_size;
      }
    }
    C.setZero(bound, te);
    couplings.clear();
    D = 0;
    auto coupling_row = [&](int local, int ta) {
      int& c = slot[local];
      if (c < 0) {
        c = static_cast<int>(couplings.size());
        couplings.push_back(Coupling{local, D, locals[local].offset, ta});
        D += ta;
      }
      return couplings[c].row;
    };
    bool ok = true;
    for (int f : locals[e].factors) {
      if (!linearize(f)) {
        ok = false;
        break;
      }
      const std::vector<int>& keys = fl[f].effective;
      size_t ie = 0;
      while (keys[ie] != e) ++ie;
      if (J[ie] == nullptr) continue;
      if (normal) {
        const int ce = ncol[ie];
        *Hee += Hn.block(ce, ce, te, te);
        *ge += gn.segment(ce, te);
        for (size_t a = 0; a < keys.size(); ++a) {
          if (a == ie) continue;
          const int ta = locals[keys[a]].info->tangent_size;
          C.block(coupling_row(keys[a], ta), 0, ta, te) +=
              Hn.block(ncol[a], ce, ta, te);
        }
      } else {
        const MatrixRM& Je = *J[ie];
        Hee->noalias() += Je.transpose() * Je;
        ge->noalias() += Je.transpose() * r;
        for (size_t a = 0; a < keys.size(); ++a) {
          if (a == ie || J[a] == nullptr) continue;
          const MatrixRM& Ja = *J[a];
          const int ta = static_cast<int>(Ja.cols());
          C.block(coupling_row(keys[a], ta), 0, ta, te).noalias() +=
              Ja.transpose() * Je;
        }
      }
      add_to_system(f, static_cast<int>(ie));
    }
    for (const Coupling& c : couplings) slot[c.local] = -1;
    return ok;
  };
  // Only blocks whose factors are all linearised through their Jacobians.
  auto batchable = [&](int e) {
    if (!batched || locals[e].info->tangent_size > kBatchColumns) return false;
    for (int f : locals[e].factors) {
      if (fl[f].prior != nullptr) return false;
    }
    return true;
  };
  auto eliminate_batched = [&](int e) {
    const int te = locals[e].info->tangent_size;
    if (!gather(e, &Hee_b, &ge_b)) return false;
    if (couplings.empty()) return true;  // nothing to carry over
    // Xt = F^T C^T (columns: the coupled blocks' rows), ye = F^T g_e.
    Xt = C.topRows(D).transpose();
    ye = ge_b;
    int cols = te;
    Eigen::LLT<Eigen::MatrixXd> llt;
    if (CertifiedCholesky(Hee_b, eps, &llt)) {
      llt.matrixL().solveInPlace(Xt);
      llt.matrixL().solveInPlace(ye);
    } else {
      // F = V_k S_k^{-1/2} over the eigenvalues above the threshold.
      const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Hee_b);
      const Eigen::VectorXd& l = es.eigenvalues();
      const double lmax = l.size() > 0 ? l.maxCoeff() : 0.0;
      std::vector<int> keep;
      for (int i = 0; i < te; ++i) {
        if (lmax > 0.0 && l[i] > eps * lmax) keep.push_back(i);
      }
      cols = static_cast<int>(keep.size());
      if (cols == 0) return true;
      Fe.resize(te, cols);
      for (int i = 0; i < cols; ++i) {
        Fe.col(i) = es.eigenvectors().col(keep[i]) / std::sqrt(l[keep[i]]);
      }
      Xt = (Fe.transpose() * C.topRows(D).transpose()).eval();
      ye = (Fe.transpose() * ge_b).eval();
    }
    if (batch_cols + cols > kBatchColumns) flush_batch();
    if (W.rows() < dim || W.cols() < kBatchColumns) {
      W.setZero(dim, kBatchColumns);
    }
    for (const Coupling& c : couplings) {
      int& row = batch_row[c.local];
      if (row < 0) {
        row = batch_rows;
        batch_rows += c.size;
        batch_blocks.push_back(c.local);
      }
      const auto Xa = Xt.middleCols(c.row, c.size).transpose();
      W.block(row, batch_cols, c.size, cols) = Xa;
      g.segment(c.offset, c.size).noalias() -= Xa * ye;
    }
    batch_cols += cols;
    return true;
  };

  for (int e : independent) {
    if (batchable(e)) {
      if (!eliminate_batched(e)) {
        if (error) *error = "marginalize: a blanket factor failed to evaluate";
        return false;
      }
      continue;
    }
    const int te = locals[e].info->tangent_size;
    Eigen::MatrixXd Hee;
    Eigen::VectorXd ge;
    if (!gather(e, &Hee, &ge)) {
      if (error) *error = "marginalize: a blanket factor failed to evaluate";
      return false;
    }
    if (couplings.empty()) continue;  // nothing to carry over
    const Eigen::MatrixXd Hee_inv =
        reference ? PseudoInverse(Hee, eps) : SmallPseudoInverse(Hee, eps);
    // H_RR -= H_Re H_ee^+ H_eR and g_R -= H_Re H_ee^+ g_e for all the
    // coupled blocks at once: C stacked in offset order, so that blocks at
    // consecutive offsets (a track's poses) are one run of rows, and each
    // pair of runs is one block update of H.
    std::sort(couplings.begin(),
              couplings.end(),
              [](const Coupling& x, const Coupling& y) {
                return x.offset < y.offset;
              });
    Cs.resize(D, te);
    int row = 0;
    for (const Coupling& c : couplings) {
      Cs.middleRows(row, c.size) = C.middleRows(c.row, c.size);
      row += c.size;
    }
    M.noalias() = Cs * Hee_inv;
    P.noalias() = M * Cs.transpose();
    Cg.noalias() = Cs * (Hee_inv * ge);
    runs.clear();
    row = 0;
    for (const Coupling& c : couplings) {
      if (!runs.empty() && runs.back().offset + runs.back().size == c.offset) {
        runs.back().size += c.size;
      } else {
        runs.push_back(Run{c.offset, row, c.size});
      }
      row += c.size;
    }
    for (const Run& a : runs) {
      g.segment(a.offset, a.size) -= Cg.segment(a.row, a.size);
      for (const Run& b : runs) {
        H.block(a.offset, b.offset, a.size, b.size) -=
            P.block(a.row, b.row, a.size, b.size);
      }
    }
  }

  flush_batch();

  // Dense Schur complement of the rest of M onto K.
  Eigen::MatrixXd Hs;
  Eigen::VectorXd gs;
  if (dim_k > 0) DenseSchurComplement(H, g, dim_m, eps, reference, &Hs, &gs);

  if (reduced != nullptr) {
    reduced->keys.clear();
    for (int l : order_k) reduced->keys.push_back(locals[l].key);
    reduced->H = dim_k > 0 ? Hs : Eigen::MatrixXd(0, 0);
    reduced->g = dim_k > 0 ? gs : Eigen::VectorXd(0);
    return true;
  }
  // The prior: H*, g* over the kept blocks, factored (FactorPrior: a square
  // root of H*, SquareRoot) unless the caller does that later.
  prior->kept.clear();
  for (int l : order_k) prior->kept.push_back(locals[l].key);
  prior->specs.clear();
  prior->J.resize(0, dim_k);
  prior->r0.resize(0);
  prior->JtJ.resize(0, 0);
  prior->Jtr0.resize(0);
  prior->factored = false;
  if (dim_k > 0) {
    prior->JtJ = Hs;
    prior->Jtr0 = gs;
    for (int l : order_k) {
      const BlockInfo& info = *locals[l].info;
      MarginalPriorFactor::BlockSpec spec;
      spec.size = info.size;
      spec.tangent_size = info.tangent_size;
      spec.manifold = info.manifold;
      spec.x0.assign(info.data, info.data + info.size);
      prior->specs.push_back(std::move(spec));
    }
    rep.marginal_hessian = std::move(Hs);
  }

  rep.num_marginalized_blocks = static_cast<int>(marg.size());
  rep.num_kept_blocks = static_cast<int>(order_k.size());
  rep.num_blanket_factors = static_cast<int>(blanket.size());
  rep.marginalized_dim = dim_m + dim_e;
  rep.kept_dim = dim_k;
  rep.prior_rank = 0;
  if (factor) FactorPrior(prior, &rep);
  return true;
}

void Marginalizer::FactorPrior(Prior* prior, Report* report) const {
  if (prior->factored) return;
  prior->factored = true;
  const Eigen::MatrixXd H = std::move(prior->JtJ);
  const Eigen::VectorXd g = std::move(prior->Jtr0);
  prior->J.resize(0, H.cols());
  prior->r0.resize(0);
  prior->JtJ.resize(0, 0);
  prior->Jtr0.resize(0);
  if (H.size() > 0) {
    SquareRoot(H,
               g,
               options_.relative_eigenvalue_threshold,
               options_.reference_factorizations,
               options_.report_eigenvalues,
               &prior->J,
               &prior->r0,
               &prior->JtJ,
               &prior->Jtr0,
               &report->min_eigenvalue,
               &report->max_eigenvalue,
               &report->square_root);
  }
  report->prior_rank = static_cast<int>(prior->r0.size());
}

bool Marginalizer::MergeSharedBlocks(std::vector<Prior>* priors,
                                     std::vector<Report>* reports,
                                     Prior* merged,
                                     Report* merged_report) const {
  const double eps = options_.relative_eigenvalue_threshold;
  const bool keep_constant = options_.merged_cost_constant;
  // The blocks kept by two or more priors, in key order, with their specs
  // (the linearisation points agree: every prior read the same window).
  std::map<Key, int> count;
  std::map<Key, MarginalPriorFactor::BlockSpec> spec_of;  // copies
  for (const Prior& p : *priors) {
    if (p.factored) return false;  // the caller's contract (header)
    if (p.empty()) continue;
    for (size_t b = 0; b < p.kept.size(); ++b) {
      ++count[p.kept[b]];
      spec_of.emplace(p.kept[b], p.specs[b]);
    }
  }
  std::map<Key, int> offset;  // tangent offset in the shared system
  int dim_s = 0;
  for (const auto& [key, n] : count) {
    if (n < 2) continue;
    offset[key] = dim_s;
    dim_s += spec_of.at(key).tangent_size;
  }
  if (dim_s == 0) return false;

  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(dim_s, dim_s);
  Eigen::VectorXd s = Eigen::VectorXd::Zero(dim_s);
  double constant = 0.0;  // sum of the moved parts of the priors' ||r0||^2
  bool any = false;
  for (size_t g = 0; g < priors->size(); ++g) {
    Prior& p = (*priors)[g];
    if (p.empty()) continue;
    // Tangent indices of the prior's own (O) and shared (P) blocks; `to_s`
    // maps each P index to the shared system.
    std::vector<int> io, ip, to_s;
    std::vector<size_t> bo, bp;
    int c = 0;
    for (size_t b = 0; b < p.kept.size(); ++b) {
      const int t = p.specs[b].tangent_size;
      auto it = offset.find(p.kept[b]);
      for (int k = 0; k < t; ++k) {
        if (it == offset.end()) {
          io.push_back(c + k);
        } else {
          ip.push_back(c + k);
          to_s.push_back(it->second + k);
        }
      }
      (it == offset.end() ? bo : bp).push_back(b);
      c += t;
    }
    if (ip.empty()) continue;
    const Eigen::MatrixXd& H = p.JtJ;  // H*, g*: not factored yet
    const Eigen::VectorXd& gv = p.Jtr0;
    const int no = static_cast<int>(io.size());
    const int np = static_cast<int>(ip.size());
    // (The copies below walk the column-major matrices by column.)
    Eigen::MatrixXd Hpp(np, np);
    for (int b = 0; b < np; ++b)
      for (int a = 0; a < np; ++a) Hpp(a, b) = H(ip[a], ip[b]);
    Eigen::VectorXd gp(np);
    for (int a = 0; a < np; ++a) gp[a] = gv[ip[a]];
    if (no == 0) {
      // Only shared blocks: the whole prior moves (its constant from its
      // square root).
      for (int a = 0; a < np; ++a) s[to_s[a]] += gp[a];
      for (int b = 0; b < np; ++b)
        for (int a = 0; a < np; ++a) S(to_s[a], to_s[b]) += Hpp(a, b);
      if (keep_constant) {
        FactorPrior(&p, &(*reports)[g]);
        constant += p.r0.squaredNorm();
      } else {
        p.factored = true;  // nothing left to factor
        p.JtJ.resize(0, 0);
        p.Jtr0.resize(0);
      }
      p.r0.resize(0);
      p.J.resize(0, 0);
      (*reports)[g].prior_rank = 0;
      any = true;
      continue;
    }
    Eigen::MatrixXd Hoo(no, no), Hop(no, np);
    Eigen::VectorXd go(no);
    for (int a = 0; a < no; ++a) go[a] = gv[io[a]];
    for (int b = 0; b < no; ++b)
      for (int a = 0; a < no; ++a)
        Hoo(a, b) = 0.5 * (H(io[a], io[b]) + H(io[b], io[a]));
    for (int b = 0; b < np; ++b)
      for (int a = 0; a < no; ++a) Hop(a, b) = H(io[a], ip[b]);
    // The rows over O: J_O (rows x no) with J_O^T J_O = A and J_O^T r_O = a,
    // and Y (rows x np) with J_O^T Y = B. Upper triangular J_O = L^T when A
    // is certified (Y = L^{-1} B); else A carries a gauge (an object's
    // re-anchoring that only the eliminated ego pose fixed): the truncated
    // pivoted root of A (TruncatedRoot; B's columns lie in A's range since H
    // is PSD).
    Eigen::MatrixXd Jo, Y;
    Eigen::VectorXd ro;
    bool triangular = false;
    {
      Eigen::LLT<Eigen::MatrixXd> llt;
      if (CertifiedCholesky(Hoo, eps, &llt)) {
        Jo = llt.matrixU();
        Y = Hop;
        llt.matrixL().solveInPlace(Y);
        ro = go;
        llt.matrixL().solveInPlace(ro);
        triangular = true;
      } else if (!TruncatedRoot(
                     Hoo, Hop, go, eps, &Jo, &Y, &ro, nullptr, H.norm())) {
        continue;  // kept whole
      }
    }
    const int rows = static_cast<int>(Jo.rows());
    // Y^T Y from its lower triangle (half the products), mirrored.
    Eigen::MatrixXd YtY = Eigen::MatrixXd::Zero(np, np);
    YtY.selfadjointView<Eigen::Lower>().rankUpdate(Y.transpose());
    YtY.triangularView<Eigen::StrictlyUpper>() = YtY.transpose();
    const Eigen::VectorXd Ytr = Y.transpose() * ro;
    for (int a = 0; a < np; ++a) s[to_s[a]] += gp[a] - Ytr[a];
    for (int b = 0; b < np; ++b)
      for (int a = 0; a < np; ++a) S(to_s[a], to_s[b]) += Hpp(a, b) - YtY(a, b);
    // The constant: the prior's ||r0||^2 = g^T H^+ g is the rows'
    // ||r_O||^2 plus s_g^T S_g^+ s_g (block elimination); the latter moves,
    // from a root of S_g.
    if (keep_constant) {
      Eigen::MatrixXd Sg = Hpp - YtY;
      Sg = (0.5 * (Sg + Sg.transpose())).eval();
      constant += SquareRootConstant(Sg, gp - Ytr, eps);
    }
    // The rows over [O, P] (blocks reordered so: upper trapezoidal on the
    // Cholesky path).
    Prior split;
    for (size_t b : bo) {
      split.kept.push_back(p.kept[b]);
      split.specs.push_back(std::move(p.specs[b]));
    }
    for (size_t b : bp) {
      split.kept.push_back(p.kept[b]);
      split.specs.push_back(std::move(p.specs[b]));
    }
    split.J.resize(rows, no + np);
    split.J.leftCols(no) = Jo;
    split.J.rightCols(np) = Y;
    split.r0 = ro;
    if (triangular) {
      // J_O^T J_O = A, J_O^T Y = B, J_O^T r_O = a exactly.
      split.JtJ.resize(no + np, no + np);
      split.JtJ.topLeftCorner(no, no) = Hoo;
      split.JtJ.topRightCorner(no, np) = Hop;
      split.JtJ.bottomLeftCorner(np, no) = Hop.transpose();
      split.JtJ.bottomRightCorner(np, np) = YtY;
      split.Jtr0.resize(no + np);
      split.Jtr0.head(no) = go;
      split.Jtr0.tail(np) = Ytr;
    } else {
      split.JtJ = split.J.transpose() * split.J;
      split.Jtr0 = split.J.transpose() * split.r0;
    }
    p = std::move(split);
    (*reports)[g].prior_rank = rows;
    (*reports)[g].square_root =
        triangular ? "split cholesky" : "split truncated";
    any = true;
  }
  if (!any) return false;

  S = (0.5 * (S + S.transpose())).eval();
  *merged = Prior();
  *merged_report = Report();
  for (const auto& [key, off] : offset) {
    merged->kept.push_back(key);
    merged->specs.push_back(spec_of.at(key));
  }
  SquareRoot(S,
             s,
             eps,
             /*reference=*/false,
             options_.report_eigenvalues,
             &merged->J,
             &merged->r0,
             &merged->JtJ,
             &merged->Jtr0,
             &merged_report->min_eigenvalue,
             &merged_report->max_eigenvalue,
             &merged_report->square_root);
  // The cost's constant: what the moved parts' ||r0||^2 exceed the shared
  // prior's by (>= 0 up to round-off), in a row of zeros.
  // (Not for a round-off remainder: the sums agree when the groups' shared
  // parts have independent ranges.)
  const double rest = constant - merged->r0.squaredNorm();
  if (keep_constant && rest > 1e-12 * std::max(1.0, constant) &&
      merged->r0.size() > 0) {
    const Eigen::Index rows = merged->J.rows();
    merged->J.conservativeResize(rows + 1, Eigen::NoChange);
    merged->J.row(rows).setZero();
    merged->r0.conservativeResize(rows + 1);
    merged->r0[rows] = std::sqrt(rest);
  }
  merged_report->num_kept_blocks = static_cast<int>(merged->kept.size());
  merged_report->kept_dim = dim_s;
  merged_report->prior_rank = static_cast<int>(merged->r0.size());
  merged_report->marginal_hessian = std::move(S);
  return true;
}

bool Marginalizer::Marginalize(const std::vector<Key>& keys,
                               Window* window,
                               Report* report,
                               std::string* error) const {
  Report local_report;
  Report& rep = report ? *report : local_report;
  rep = Report();
  const std::set<Key> marg(keys.begin(), keys.end());
  for (const Key& key : marg) {
    if (!window->Has(key)) {
      if (error) *error = "marginalize: unknown block " + KeyToString(key);
      return false;
    }
  }

  // The factors touching M: the estimation blanket and the dropped rest.
  // In insertion order, so that the prior does not depend on heap addresses.
  std::vector<ceres::ResidualBlockId> blanket;
  for (ceres::ResidualBlockId id :
       window->FactorsOfAny(std::vector<Key>(marg.begin(), marg.end()))) {
    const FactorInfo* f = window->Factor(id);
    if (f != nullptr && f->owner == Module::kEstimation && !f->directed) {
      blanket.push_back(id);
    } else {
      ++rep.num_dropped_factors;
    }
  }
  Prior prior;
  const int dropped = rep.num_dropped_factors;
  if (!ComputePrior(marg, blanket, {}, {}, *window, &prior, &rep, error))
    return false;
  rep.num_dropped_factors = dropped;

  // Replace M and its factors by the prior.
  for (const Key& key : marg) window->RemoveBlock(key);
  if (rep.prior_rank > 0) {
    rep.prior = window->AddFactor(
        Module::kEstimation,
        new MarginalPriorFactor(std::move(prior.specs),
                                std::move(prior.J),
                                std::move(prior.r0),
                                options_.reference_factorizations,
                                std::move(prior.JtJ),
                                std::move(prior.Jtr0)),
        nullptr,
        prior.kept);
  }
  return true;
}

bool Marginalizer::MarginalizeGroups(const std::vector<Group>& groups,
                                     Window* window,
                                     std::vector<Report>* reports,
                                     std::string* error,
                                     const Common* common) const {
  std::vector<Report> local_reports;
  std::vector<Report>& reps = reports ? *reports : local_reports;
  reps.assign(groups.size(), Report());
  std::set<Key> marg;
  for (const Group& g : groups) {
    for (const Key& key : g.keys) {
      if (!window->Has(key)) {
        if (error) *error = "marginalize: unknown block " + KeyToString(key);
        return false;
      }
      marg.insert(key);
    }
  }
  std::set<Key> common_keys;
  if (common != nullptr) {
    for (const Key& key : common->keys) {
      if (!window->Has(key)) {
        if (error) *error = "marginalize: unknown block " + KeyToString(key);
        return false;
      }
      marg.insert(key);
      common_keys.insert(key);
    }
    double total = 0.0;
    for (const Group& g : groups) total += g.common_weight;
    if (std::abs(total - 1.0) > 1e-9) {
      if (error)
        *error = "marginalize: the common part's weights do not sum to 1";
      return false;
    }
  }
  // Every blanket factor in exactly one group or shared with weights
  // summing to 1; groups touch marginalised blocks only among their keys
  // and substitutions.
  // Lookups only (their order reaches nothing).
  const std::unordered_set<Key, KeyHash> marg_lookup(marg.begin(), marg.end());
  std::unordered_set<ceres::ResidualBlockId> owned;
  std::map<ceres::ResidualBlockId, double> share;
  std::vector<std::map<ceres::ResidualBlockId, double>> weights(groups.size());
  std::vector<std::vector<ceres::ResidualBlockId>> blankets(groups.size());
  for (size_t g = 0; g < groups.size(); ++g) {
    const std::unordered_set<Key, KeyHash> own(groups[g].keys.begin(),
                                               groups[g].keys.end());
    std::unordered_set<Key, KeyHash> from;
    for (const Substitution& s : groups[g].substitutions) {
      if (!window->Has(s.to) || marg.count(s.to) ||
          window->Find(s.from) == nullptr ||
          s.A.rows() != window->Find(s.from)->tangent_size ||
          s.A.cols() != window->Find(s.to)->tangent_size) {
        if (error)
          *error = "marginalize: bad substitution of " + KeyToString(s.from);
        return false;
      }
      from.insert(s.from);
    }
    std::vector<ceres::ResidualBlockId>& blanket = blankets[g];
    for (ceres::ResidualBlockId id : groups[g].factors) {
      if (!owned.insert(id).second) {
        if (error) *error = "marginalize: a factor is in two groups";
        return false;
      }
      blanket.push_back(id);
    }
    for (const SharedFactor& sf : groups[g].shared) {
      if (!(sf.weight > 0.0) || weights[g].count(sf.id)) {
        if (error) *error = "marginalize: bad shared factor weight";
        return false;
      }
      share[sf.id] += sf.weight;
      weights[g][sf.id] = sf.weight;
      blanket.push_back(sf.id);
    }
    for (ceres::ResidualBlockId id : blanket) {
      const FactorInfo* f = window->Factor(id);
      if (f == nullptr || f->owner != Module::kEstimation || f->directed) {
        if (error)
          *error =
              "marginalize: a group factor is unknown or not an undirected "
              "estimation factor";
        return false;
      }
      for (const Key& key : f->keys) {
        if (marg_lookup.count(key) && !own.count(key) && !from.count(key)) {
          if (error)
            *error = "marginalize: a factor of group " + std::to_string(g) +
                     " touches " + KeyToString(key) +
                     ", marginalised by another group";
          return false;
        }
      }
    }
  }
  if (common != nullptr) {
    for (ceres::ResidualBlockId id : common->factors) {
      const FactorInfo* f = window->Factor(id);
      if (f == nullptr || f->owner != Module::kEstimation || f->directed ||
          !owned.insert(id).second) {
        if (error)
          *error =
              "marginalize: a common factor is unknown, not an undirected "
              "estimation factor, or also in a group";
        return false;
      }
    }
  }
  for (const auto& [id, total] : share) {
    if (owned.count(id) || std::abs(total - 1.0) > 1e-9) {
      if (error)
        *error =
            "marginalize: a shared factor's weights do not sum to 1 (or it "
            "is also owned by a group)";
      return false;
    }
  }
  int dropped = 0;
  {
    // Counted once each; the order reaches nothing.
    std::vector<ceres::ResidualBlockId> touching, ids;
    for (const Key& key : marg) {
      window->problem().GetResidualBlocksForParameterBlock(window->Data(key),
                                                           &ids);
      touching.insert(touching.end(), ids.begin(), ids.end());
    }
    std::sort(touching.begin(), touching.end());
    touching.erase(std::unique(touching.begin(), touching.end()),
                   touching.end());
    for (ceres::ResidualBlockId id : touching) {
      const FactorInfo* f = window->Factor(id);
      if (owned.count(id) || share.count(id)) continue;
      if (f != nullptr && f->owner == Module::kEstimation && !f->directed) {
        if (error)
          *error =
              "marginalize: an estimation factor touching a marginalised "
              "block is in no group";
        return false;
      }
      ++dropped;
    }
  }
  Dense common_system;
  if (common != nullptr) {
    std::vector<ceres::ResidualBlockId> blanket = common->factors;
    window->SortByInsertion(&blanket);
    Prior unused;
    Report unused_report;
    if (!ComputePrior(common_keys,
                      blanket,
                      {},
                      {},
                      *window,
                      &unused,
                      &unused_report,
                      error,
                      nullptr,
                      0.0,
                      &common_system))
      return false;
    // The reduced common blocks that are marginalised must be eliminated by
    // every group that takes a share.
    for (const Key& key : common_system.keys) {
      if (!marg.count(key)) continue;
      for (const Group& g : groups) {
        if (g.common_weight > 0.0 &&
            std::find(g.keys.begin(), g.keys.end(), key) == g.keys.end()) {
          if (error)
            *error = "marginalize: " + KeyToString(key) +
                     " of the common part is not eliminated by every group";
          return false;
        }
      }
    }
  }
  // With the merge, the group priors are factored only if they are not
  // split (MergeSharedBlocks factors what it needs).
  const bool merge =
      options_.merge_shared_blocks && !options_.reference_factorizations;
  std::vector<Prior> priors(groups.size());
  for (size_t g = 0; g < groups.size(); ++g) {
    std::vector<ceres::ResidualBlockId>& blanket = blankets[g];
    window->SortByInsertion(&blanket);
    const std::set<Key> keys(groups[g].keys.begin(), groups[g].keys.end());
    if (!ComputePrior(keys,
                      blanket,
                      weights[g],
                      groups[g].substitutions,
                      *window,
                      &priors[g],
                      &reps[g],
                      error,
                      common != nullptr ? &common_system : nullptr,
                      groups[g].common_weight,
                      nullptr,
                      /*factor=*/!merge))
      return false;
  }
  if (!reps.empty()) reps.front().num_dropped_factors = dropped;
  Prior merged;
  Report merged_report;
  const bool have_merged =
      merge && MergeSharedBlocks(&priors, &reps, &merged, &merged_report);
  for (size_t g = 0; g < groups.size(); ++g) FactorPrior(&priors[g], &reps[g]);
  if (have_merged) {
    priors.push_back(std::move(merged));
    reps.push_back(std::move(merged_report));
  }
  for (const Key& key : marg) window->RemoveBlock(key);
  for (size_t g = 0; g < priors.size(); ++g) {
    if (reps[g].prior_rank == 0) continue;
    reps[g].prior = window->AddFactor(
        Module::kEstimation,
        new MarginalPriorFactor(std::move(priors[g].specs),
                                std::move(priors[g].J),
                                std::move(priors[g].r0),
                                options_.reference_factorizations,
                                std::move(priors[g].JtJ),
                                std::move(priors[g].Jtr0)),
        nullptr,
        priors[g].kept);
  }
  return true;
}

}  // namespace dynojepp

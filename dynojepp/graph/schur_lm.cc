#include "dynojepp/graph/schur_lm.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <type_traits>
#include <unordered_map>
#include <utility>

#include "Eigen/Cholesky"
#include "Eigen/Core"
#include "dynojepp/geometry/se3_manifold.h"
#include "dynojepp/geometry/tangent_jacobians.h"

namespace dynojepp {

namespace {

using RowMat =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using ConstRowMap = Eigen::Map<const RowMat>;
using ConstVecMap = Eigen::Map<const Eigen::VectorXd>;
using VecMap = Eigen::Map<Eigen::VectorXd>;
template <int R, int C>
using FixedCell =
    Eigen::Map<const Eigen::Matrix<double, R, C, Eigen::RowMajor>>;
// (N may be Eigen::Dynamic: then the Map takes the size.)
template <int N>
using FixedVec = Eigen::Map<Eigen::Matrix<double, N, 1>>;
template <int N>
using ConstFixedVec = Eigen::Map<const Eigen::Matrix<double, N, 1>>;

double Now() {
  return std::chrono::duration<double>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// The shapes of Jacobian cells (rows x cols, row-major) with fixed-size
// kernels: point observations (3 x 6 pose, 3 x 3 point), pose factors
// (6 x 6), and tall cells of 6 or 3 columns (priors).
enum CellKind : int { k3x6, k3x3, k6x6, kNx6, kNx3, kNxN };

inline CellKind KindOf(int rows, int cols) {
  if (rows == 3 && cols == 6) return k3x6;
  if (rows == 3 && cols == 3) return k3x3;
  if (rows == 6 && cols == 6) return k6x6;
  if (cols == 6) return kNx6;
  if (cols == 3) return kNx3;
  return kNxN;
}

template <int C>
using TallCell =
    Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, C, Eigen::RowMajor>>;

// The cell kernels are inlined into their loops (as calls: 1.8 % more
// instructions per bench step).
#if defined(__GNUC__)
#define DYNOJEPP_INLINE inline __attribute__((always_inline))
#else
#define DYNOJEPP_INLINE inline
#endif

// Calls op(J) with the cell J (rows x cols, row-major) mapped at its
// kind's compile-time size.
template <typename Op>
DYNOJEPP_INLINE void WithCell(
    CellKind kind, const double* J, int rows, int cols, Op&& op) {
  switch (kind) {
    case k3x6:
      op(FixedCell<3, 6>(J));
      return;
    case k3x3:
      op(FixedCell<3, 3>(J));
      return;
    case k6x6:
      op(FixedCell<6, 6>(J));
      return;
    case kNx6:
      op(TallCell<6>(J, rows, 6));
      return;
    case kNx3:
      op(TallCell<3>(J, rows, 3));
      return;
    case kNxN:
      op(ConstRowMap(J, rows, cols));
      return;
  }
}

// z (rows) += J x, or -= with Sign -1.
template <int Sign>
DYNOJEPP_INLINE void MulAdd(CellKind kind,
                            const double* J,
                            int rows,
                            int cols,
                            const double* x,
                            double* z) {
  WithCell(kind, J, rows, cols, [&](const auto& m) {
    using M = std::decay_t<decltype(m)>;
    FixedVec<M::RowsAtCompileTime> out(z, m.rows());
    const ConstFixedVec<M::ColsAtCompileTime> v(x, m.cols());
    // Not out += Sign * (m * v): Eigen moves the factor onto m and
    // evaluates (Sign m) v coefficient by coefficient in a call per
    // coefficient (issue #8: ~2 % of the step in the model-cost loop). The
    // same products and sums, so the same bits.
    if constexpr (Sign > 0) {
      out.noalias() += m * v;
    } else {
      out.noalias() -= m * v;
    }
  });
}

// y (cols) += J^T z.
DYNOJEPP_INLINE void MulTAdd(CellKind kind,
                             const double* J,
                             int rows,
                             int cols,
                             const double* z,
                             double* y) {
  WithCell(kind, J, rows, cols, [&](const auto& m) {
    using M = std::decay_t<decltype(m)>;
    FixedVec<M::ColsAtCompileTime>(y, m.cols()).noalias() +=
        m.transpose() * ConstFixedVec<M::RowsAtCompileTime>(z, m.rows());
  });
}

// The lower triangle of H (6 x 6, row-major) += J^T J for a 3 x 6 cell J,
// the commonest (a point observation's pose cell). Written out with the
// products and sums of Eigen's lazy product of the whole block, associated
// as it associates them (a0 b0 + (a1 b1 + a2 b2)): the same bits (closed-
// loop runs reproduce to the last digit), in a third of the time per cell
// in a microbenchmark, for about the same instructions (README
// "Performance", session 15). The strict upper triangle is left to
// MirrorLower.
DYNOJEPP_INLINE void AddJtJLower3x6(const double* J, double* H) {
  for (int i = 0; i < 6; ++i) {
    for (int k = 0; k <= i; ++k)
      H[6 * i + k] +=
          J[i] * J[k] + (J[6 + i] * J[6 + k] + J[12 + i] * J[12 + k]);
  }
}

// The strict upper triangle of H (n x n, row-major) from its lower one.
inline void MirrorLower(double* H, int n) {
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < i; ++k) H[n * k + i] = H[n * i + k];
  }
}

// H (cols x cols, row-major) += J^T J; for a 3 x 6 cell only H's lower
// triangle (MirrorLower completes it).
DYNOJEPP_INLINE void AddJtJ(
    CellKind kind, const double* J, int rows, int cols, double* H) {
  if (kind == k3x6) {
    AddJtJLower3x6(J, H);
    return;
  }
  WithCell(kind, J, rows, cols, [&](const auto& m) {
    using M = std::decay_t<decltype(m)>;
    constexpr int C = M::ColsAtCompileTime;
    Eigen::Map<Eigen::Matrix<double, C, C, Eigen::RowMajor>>(
        H, m.cols(), m.cols())
        .noalias() += m.transpose().lazyProduct(m);
  });
}

// out (rows x t) = A (rows x a) P (a x t), all row-major: an ambient
// Jacobian times the manifold's PlusJacobian.
inline void AmbientToTangent(
    const double* A, int rows, int a, const double* P, int t, double* out) {
  if (rows == 3 && a == 7 && t == 6) {
    Eigen::Map<Eigen::Matrix<double, 3, 6, Eigen::RowMajor>>(out).noalias() =
        FixedCell<3, 7>(A) * FixedCell<7, 6>(P);
  } else if (rows == 6 && a == 7 && t == 6) {
    Eigen::Map<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(out).noalias() =
        FixedCell<6, 7>(A) * FixedCell<7, 6>(P);
  } else {
    Eigen::Map<RowMat>(out, rows, t).noalias() =
        ConstRowMap(A, rows, a) * ConstRowMap(P, a, t);
  }
}

// The inverse of a symmetric positive definite n x n block (row-major, in
// place); false if its Cholesky factorisation fails.
bool InvertSpd(double* M, int n) {
  if (n == 3) {
    Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> m(M);
    const Eigen::LLT<Eigen::Matrix3d> llt(m.transpose());
    if (llt.info() != Eigen::Success) return false;
    m = llt.solve(Eigen::Matrix3d::Identity());
    return m.allFinite();
  }
  if (n == 6) {
    Eigen::Map<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>> m(M);
    const Eigen::LLT<Eigen::Matrix<double, 6, 6>> llt(m.transpose());
    if (llt.info() != Eigen::Success) return false;
    m = llt.solve(Eigen::Matrix<double, 6, 6>::Identity());
    return m.allFinite();
  }
  Eigen::Map<RowMat> m(M, n, n);
  const Eigen::LLT<Eigen::MatrixXd> llt(m.transpose());
  if (llt.info() != Eigen::Success) return false;
  m = llt.solve(Eigen::MatrixXd::Identity(n, n));
  return m.allFinite();
}

// out = M in for a t x t row-major block M (out += with Add).
template <bool Add>
inline void BlockApply(const double* M, int t, const double* in, double* out) {
  if (t == 3) {
    if (Add) {
      FixedVec<3>(out).noalias() += FixedCell<3, 3>(M) * ConstFixedVec<3>(in);
    } else {
      FixedVec<3>(out).noalias() = FixedCell<3, 3>(M) * ConstFixedVec<3>(in);
    }
  } else if (t == 6) {
    if (Add) {
      FixedVec<6>(out).noalias() += FixedCell<6, 6>(M) * ConstFixedVec<6>(in);
    } else {
      FixedVec<6>(out).noalias() = FixedCell<6, 6>(M) * ConstFixedVec<6>(in);
    }
  } else if (Add) {
    VecMap(out, t).noalias() += ConstRowMap(M, t, t) * ConstVecMap(in, t);
  } else {
    VecMap(out, t).noalias() = ConstRowMap(M, t, t) * ConstVecMap(in, t);
  }
}

// Zeroes p[0, n). A cell's rows or a block's tangent (mostly 1-6) without
// a call to memset, which GCC makes of std::fill and of a zeroing loop
// alike: the Schur product, the CG's right-hand side and back substitution
// and the model cost change zero ~40 000 such runs per bench step (issue #8).
inline void ZeroSmall(double* p, int n) {
  switch (n) {
    case 6:
      p[5] = 0.0;
      [[fallthrough]];
    case 5:
      p[4] = 0.0;
      [[fallthrough]];
    case 4:
      p[3] = 0.0;
      [[fallthrough]];
    case 3:
      p[2] = 0.0;
      [[fallthrough]];
    case 2:
      p[1] = 0.0;
      [[fallthrough]];
    case 1:
      p[0] = 0.0;
      [[fallthrough]];
    case 0:
      return;
    default:
      std::fill(p, p + n, 0.0);
  }
}

// Eliminated blocks up to this tangent size (larger ones stay in F).
constexpr int kMaxTangent = 16;
// How many factors ahead the passes over the factors prefetch their cost
// and loss objects (Build, Evaluate).
constexpr size_t kPrefetchAhead = 4;

// The linear solvers that solve the LM system exactly (up to round-off).
bool IsExact(ceres::LinearSolverType type) {
  return type == ceres::DENSE_NORMAL_CHOLESKY || type == ceres::DENSE_QR ||
         type == ceres::SPARSE_NORMAL_CHOLESKY || type == ceres::DENSE_SCHUR ||
         type == ceres::SPARSE_SCHUR;
}

// A symmetric matrix stored over its envelope: row i holds columns
// first[i]..i at off[i] (off[n] entries in all). In place, its Cholesky
// factor L (A = L L^T) over the same envelope, row by row: L(i, j) = (A(i,
// j) - sum_k L(i, k) L(j, k)) / L(j, j), k from the later of the two rows'
// first columns. False if A is not (numerically) positive definite.
bool EnvelopeCholesky(int n, const int* first, const size_t* off, double* L) {
  for (int i = 0; i < n; ++i) {
    const int fi = first[i];
    double* Li = L + off[i] - fi;  // Li[j] = L(i, j)
    for (int j = fi; j < i; ++j) {
      const int fj = first[j];
      const double* Lj = L + off[j] - fj;
      double sum = Li[j];
      for (int k = std::max(fi, fj); k < j; ++k) sum -= Li[k] * Lj[k];
      Li[j] = sum / Lj[j];
    }
    double d = Li[i];
    for (int k = fi; k < i; ++k) d -= Li[k] * Li[k];
    if (!(d > 0.0) || !std::isfinite(d)) return false;
    Li[i] = std::sqrt(d);
  }
  return true;
}

// Adds J_a^T J_b (J_a rows x ta, J_b rows x tb, row-major) to the
// envelope-stored matrix M (EnvelopeCholesky's layout) at rows row_a...,
// columns col_b...; a diagonal block (row_a == col_b) only on and below the
// diagonal.
void AddCellProductToEnvelope(const double* Ja,
                              int ta,
                              const double* Jb,
                              int tb,
                              int rows,
                              int row_a,
                              int col_b,
                              const int* first,
                              const size_t* off,
                              double* M) {
  for (int i = 0; i < ta; ++i) {
    const int row = row_a + i;
    double* dst = M + off[row] + (col_b - first[row]);
    const int n = col_b == row_a ? i + 1 : tb;
    for (int j = 0; j < n; ++j) {
      double sum = 0.0;
      for (int r = 0; r < rows; ++r) sum += Ja[r * ta + i] * Jb[r * tb + j];
      dst[j] += sum;
    }
  }
}

// y <- (L L^T)^-1 y for EnvelopeCholesky's factor L.
void EnvelopeSolve(
    int n, const int* first, const size_t* off, const double* L, double* y) {
  for (int i = 0; i < n; ++i) {
    const int fi = first[i];
    const double* Li = L + off[i] - fi;
    double sum = y[i];
    for (int k = fi; k < i; ++k) sum -= Li[k] * y[k];
    y[i] = sum / Li[i];
  }
  for (int i = n - 1; i >= 0; --i) {
    const int fi = first[i];
    const double* Li = L + off[i] - fi;
    y[i] /= Li[i];
    for (int k = fi; k < i; ++k) y[k] -= Li[k] * y[i];
  }
}

class SchurLm {
 public:
  // The solve's options, window and fixed factors (SchurLmSolve); the
  // buffers below keep their capacity from one solve to the next.
  void Reset(const ceres::Solver::Options& options,
             Window* window,
             bool fixed_factors,
             bool first_candidate_jacobians,
             bool chain_preconditioner) {
    options_ = &options;
    window_ = window;
    fixed_factors_ = fixed_factors;
    first_candidate_jacobians_ = first_candidate_jacobians;
    chain_preconditioner_ = chain_preconditioner;
    exact_ = IsExact(options.linear_solver_type);
  }

  void Solve(const std::vector<Key>& variable, ceres::Solver::Summary* s);

 private:
  struct Var {
    double* data = nullptr;
    const ceres::Manifold* manifold = nullptr;
    bool se3 = false;  // manifold is an SE3Manifold
    int size = 0;
    int tangent = 0;
    int offset = 0;      // in the tangent vector (E blocks first)
    int ambient = 0;     // in the ambient vector
    int plus_jac = -1;   // in plus_jac_ (size x tangent), if a manifold
    int block_diag = 0;  // its (tangent x tangent) block in block_diag_
    bool e = false;
    int64_t chain = -1;  // BlockInfo::chain
    int64_t frame = 0;   // BlockInfo::frame
    int pc_row = -1;     // F blocks of a chain: first row in the chain system
  };
  struct Param {
    int var = -1;  // -1: constant
    int jac = -1;  // its (rows x tangent) cell in jac_
  };
  struct Factor {
    const ceres::CostFunction* cost = nullptr;
    const ceres::LossFunction* loss = nullptr;
    // Its tangent-space Jacobians where every variable block's tangent is
    // the one TangentJacobians writes (a pose on SE3Manifold), else
    // nullptr (ambient Jacobians times the PlusJacobians).
    const TangentJacobians* tangent = nullptr;
    int rows = 0;
    int row = 0;    // in residuals_
    int first = 0;  // its parameters: params_[first, first + count)
    int count = 0;
    int cell = 0;  // its cells: cells_[cell, cell + cells), E cell first
    int cells = 0;
    bool has_e = false;
    bool has_f = false;
  };
  // A Jacobian cell: a factor's rows over one variable block.
  struct Cell {
    int jac = 0;  // rows x cols in jac_
    int row = 0;  // the factor's first row
    int rows = 0;
    int cols = 0;  // the block's tangent size
    CellKind kind = kNxN;
    int var = 0;
    int x = -1;  // F blocks: offset in the reduced (F) vector; E: -1
    int factor = 0;
  };

  bool Build(const std::vector<Key>& variable, std::string* error);
  bool Evaluate(bool jacobians, double* cost);
  bool EvaluateFixed(double* cost);
  // The gradient and block diagonal of J^T J at the evaluated iterate, and
  // the gradient's max norm; false if either is not finite (a non-finite
  // Jacobian entry makes its column's diagonal entry so).
  bool Linearize(double* gradient_max);
  // The LM step for damping diag / radius into step_; false if the linear
  // solver failed. CG iterations in *iterations.
  bool ComputeStep(double radius, int* iterations);
  void SchurProduct(const double* x, double* y);
  // The exact solvers' path: J^T J over the envelope (Linearize), the
  // damped system factored and solved (ComputeStep).
  void AssembleEnvelope();
  bool ExactStep();
  void Plus(const double* x, const double* delta, double* out) const;
  void Store(const double* x);
  void Load(double* x) const;

  // The chain preconditioner (SchurLmSolve): the F blocks of every chain of
  // two or more, stacked chain after chain, each chain in frame order (then
  // program order), their block of J^T J + D_F stored over its envelope
  // (pc_first_, pc_off_; no entry couples two chains) and factored in
  // pc_l_. pc_index_[i]: row i's position in the reduced (F) vector.
  // pc_pairs_: the off-diagonal J_a^T J_b cells, a later in the chain than
  // b, of every factor over two blocks of one chain.
  struct ChainPair {
    int jac_a = 0, jac_b = 0;  // the cells in jac_
    int rows = 0, ta = 0, tb = 0;
    int row_a = 0, row_b = 0;  // the blocks' first rows in the chain system
  };
  void BuildChains();
  bool FactorChains();
  bool chain_preconditioner_ = false;
  int pc_dim_ = 0;
  std::vector<int> pc_first_, pc_index_, pc_vars_;
  std::vector<size_t> pc_off_;
  std::vector<double> pc_l_, pc_y_;
  std::vector<ChainPair> pc_pairs_;

  const ceres::Solver::Options* options_ = nullptr;
  Window* window_ = nullptr;
  bool fixed_factors_ = true;
  bool first_candidate_jacobians_ = false;
  // An exact linear solver (SPARSE_SCHUR, DENSE_QR, ...): no eliminated
  // blocks; the step solves (J^T J + D) step = -g with a Cholesky
  // factorisation over the envelope of J^T J, the blocks in reverse
  // Cuthill-McKee order (row i holds columns env_first_[i]..i at
  // env_off_[i]; Cholesky keeps the envelope). Mathematically Ceres' step,
  // whatever its factorisation.
  bool exact_ = false;
  std::vector<int> env_first_;
  std::vector<size_t> env_off_;
  std::vector<double> env_jtj_, env_l_;
  Window::Stage stage_;
  std::vector<Var> vars_;
  std::vector<Param> params_;
  std::vector<const double*> param_data_;
  std::vector<double*> jac_ptrs_;
  std::vector<Factor> factors_;
  std::vector<Cell> cells_;    // every factor's, in factor order
  std::vector<Cell> f_cells_;  // the F cells, in factor order
  std::vector<int> e_vars_, f_vars_;
  // Per E block (index into e_vars_) its cells in factors with F cells
  // (CSR): the factors the elimination couples to the reduced system.
  std::vector<int> e_first_;
  std::vector<Cell> e_cells_;
  // Per E cell (index into e_cells_) the F cells of its factor (CSR
  // e_f_first_ over e_f_cells_, copies in the factor's order): the right
  // side and the back substitution walk them in E order, where a lookup
  // through factors_ and cells_ is a cache miss per cell (issue #8).
  std::vector<int> e_f_first_;
  std::vector<Cell> e_f_cells_;
  // The Schur product's fused path for the usual pattern, a point (3-D E
  // block) whose every coupling factor has one 3 x 6 F cell (its static
  // observations): per such E block its observations (PairObs, CSR
  // pair_first_ over pair_e_), done in one pass without the rows of z.
  // f_generic_ are the other F cells, generic_rows_ their factors' rows
  // (row, rows), e_generic_ the other E blocks (indices into e_vars_).
  struct PairObs {
    int jac = 0;  // the factor's cells: E (3 x 3) at jac, F (3 x 6) after
    int x = 0;    // the F block's offset in the reduced vector
  };
  std::vector<int> pair_e_, pair_first_, e_generic_;
  std::vector<PairObs> pair_obs_;
  std::vector<Cell> f_generic_;
  std::vector<std::pair<int, int>> generic_rows_;
  std::vector<double> pair_z_;
  int dim_ = 0, dim_e_ = 0, ambient_dim_ = 0, rows_ = 0;
  int scratch_size_ = 0;
  std::vector<double> residuals_, candidate_residuals_, jac_, plus_jac_,
      scratch_;
  // The first step's candidate is evaluated with its Jacobians (Solve) into
  // these, swapped with residuals_ and jac_ while it is evaluated and kept
  // if the step is taken.
  std::vector<double> spare_residuals_, spare_jac_;
  std::vector<double> gradient_, diagonal_, damping_;
  std::vector<double> block_diag_, inverse_;  // per var: J^T J block, inverse
  // Scratch: rows_a_ one entry per row (the Schur product, the model cost
  // change), rows_b_ one E cell's rows (the right side, the back
  // substitution).
  std::vector<double> rows_a_, rows_b_;
  std::vector<double> step_, reduced_rhs_;
  std::vector<double> cg_r_, cg_z_, cg_p_, cg_q_, cg_x_;
  std::vector<double> x_, initial_, candidate_;  // Solve's iterates
  double fixed_cost_ = 0.0;
};

bool SchurLm::Build(const std::vector<Key>& variable, std::string* error) {
  window_->BuildStage(variable, &stage_, fixed_factors_);
  const size_t nblocks = stage_.blocks.size();
  std::vector<int> var_of_block(nblocks, -1);
  std::vector<size_t> var_program;  // per var: its program index
  vars_.clear();
  for (size_t b = 0; b < nblocks; ++b) {
    if (!stage_.variable[b]) continue;
    const BlockInfo* info = stage_.blocks[b];
    Var v;
    v.data = info->data;
    v.manifold = info->manifold;
    v.se3 = dynamic_cast<const SE3Manifold*>(info->manifold) != nullptr;
    v.size = info->size;
    v.tangent = info->tangent_size;
    v.chain = info->chain;
    v.frame = info->frame;
    var_of_block[b] = static_cast<int>(vars_.size());
    vars_.push_back(v);
    var_program.push_back(stage_.program_index[b]);
  }
  // Factors and their parameters.
  factors_.clear();
  params_.clear();
  param_data_.clear();
  rows_ = 0;
  scratch_size_ = 0;
  const size_t nstage = stage_.factors.size();
  for (size_t fi = 0; fi < nstage; ++fi) {
    const Window::Stage::Factor& sf = stage_.factors[fi];
    // The cost objects are read (num_residuals, TangentSize): prefetched
    // as in Evaluate.
    if (fi + kPrefetchAhead < nstage) {
      __builtin_prefetch(stage_.factors[fi + kPrefetchAhead].cost);
      __builtin_prefetch(stage_.factors[fi + kPrefetchAhead].tangent);
    }
    Factor f;
    f.cost = sf.cost;
    f.loss = sf.loss;
    f.rows = sf.cost->num_residuals();
    f.row = rows_;
    f.first = static_cast<int>(params_.size());
    f.count = sf.count;
    rows_ += f.rows;
    int scratch = 0;
    for (int i = sf.first; i < sf.first + sf.count; ++i) {
      const int b = stage_.block_indices[i];
      Param p;
      p.var = var_of_block[b];
      params_.push_back(p);
      param_data_.push_back(stage_.blocks[b]->data);
      if (p.var >= 0 && vars_[p.var].manifold != nullptr)
        scratch += f.rows * vars_[p.var].size;
    }
    scratch_size_ = std::max(scratch_size_, scratch);
    f.tangent = sf.tangent;
    for (int i = 0; f.tangent != nullptr && i < sf.count; ++i) {
      const Param& p = params_[f.first + i];
      if (p.var < 0) continue;
      const Var& v = vars_[p.var];
      if (f.tangent->TangentSize(i) != v.tangent ||
          (v.manifold != nullptr && !v.se3))
        f.tangent = nullptr;
    }
    factors_.push_back(f);
  }
  // E blocks: Ceres' independent set (ComputeStableSchurOrdering): the
  // variable blocks in program order, stably sorted by degree (distinct
  // neighbours in the Hessian graph), taken greedily, each blocking its
  // neighbours.
  std::vector<int> first(vars_.size() + 1, 0);
  for (const Factor& f : factors_) {
    for (int k = f.first; k < f.first + f.count; ++k)
      if (params_[k].var >= 0) ++first[params_[k].var + 1];
  }
  for (size_t v = 0; v < vars_.size(); ++v) first[v + 1] += first[v];
  std::vector<int> fill(first.begin(), first.end() - 1);
  std::vector<int> of_var(first.back());  // per var: its factors
  for (size_t fi = 0; fi < factors_.size(); ++fi) {
    const Factor& f = factors_[fi];
    for (int k = f.first; k < f.first + f.count; ++k)
      if (params_[k].var >= 0)
        of_var[fill[params_[k].var]++] = static_cast<int>(fi);
  }
  std::vector<int> seen(vars_.size(), -1);
  std::vector<int> degree(vars_.size(), 0);
  for (size_t v = 0; v < vars_.size(); ++v) {
    for (int i = first[v]; i < first[v + 1]; ++i) {
      const Factor& f = factors_[of_var[i]];
      for (int k = f.first; k < f.first + f.count; ++k) {
        const int u = params_[k].var;
        if (u < 0 || u == static_cast<int>(v) || seen[u] == static_cast<int>(v))
          continue;
        seen[u] = static_cast<int>(v);
        ++degree[v];
      }
    }
  }
  std::vector<int> order(vars_.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return var_program[a] < var_program[b];
  });
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return degree[a] < degree[b];
  });
  std::vector<char> blocked(vars_.size(), 0);
  // With the chain preconditioner the blocks of a chain of two or more stay
  // in F, where it sees their couplings to each other directly (an
  // eliminated block between two would couple them only through the Schur
  // complement).
  std::vector<char> keep_in_f(vars_.size(), 0);
  if (chain_preconditioner_ && !exact_) {
    std::unordered_map<int64_t, int> chain_size;
    for (const Var& v : vars_)
      if (v.chain >= 0) ++chain_size[v.chain];
    for (size_t v = 0; v < vars_.size(); ++v)
      keep_in_f[v] = vars_[v].chain >= 0 && chain_size[vars_[v].chain] >= 2;
  }
  for (int v : order) {
    if (blocked[v] || exact_ || keep_in_f[v]) continue;
    vars_[v].e = vars_[v].tangent <= kMaxTangent;
    for (int i = first[v]; i < first[v + 1]; ++i) {
      const Factor& f = factors_[of_var[i]];
      for (int k = f.first; k < f.first + f.count; ++k)
        if (params_[k].var >= 0) blocked[params_[k].var] = 1;
    }
  }
  // The blocks in program order from here on (offsets, Ceres' column order).
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return var_program[a] < var_program[b];
  });
  if (exact_) {
    // The exact path's envelope is that of J^T J in the column order: the
    // reverse Cuthill-McKee order of the blocks (breadth first from a block
    // of least degree, neighbours by increasing degree, ties in program
    // order; reversed) keeps it narrow also when the program order is not
    // a band (e.g. a joint prediction + planning stage: the planning blocks
    // couple back to every predicted pose).
    std::vector<int> rank(vars_.size());
    for (size_t i = 0; i < order.size(); ++i)
      rank[order[i]] = static_cast<int>(i);
    std::vector<std::vector<int>> adjacent(vars_.size());
    for (size_t v = 0; v < vars_.size(); ++v) {
      for (int i = first[v]; i < first[v + 1]; ++i) {
        const Factor& f = factors_[of_var[i]];
        for (int k = f.first; k < f.first + f.count; ++k) {
          const int u = params_[k].var;
          if (u >= 0 && u != static_cast<int>(v)) adjacent[v].push_back(u);
        }
      }
      std::vector<int>& a = adjacent[v];
      std::sort(a.begin(), a.end());
      a.erase(std::unique(a.begin(), a.end()), a.end());
      std::sort(a.begin(), a.end(), [&](int x, int y) {
        return degree[x] != degree[y] ? degree[x] < degree[y]
                                      : rank[x] < rank[y];
      });
    }
    std::vector<int> by_degree = order;
    std::stable_sort(by_degree.begin(), by_degree.end(), [&](int x, int y) {
      return degree[x] < degree[y];
    });
    std::vector<char> seen_rcm(vars_.size(), 0);
    std::vector<int> rcm;
    rcm.reserve(vars_.size());
    for (int start : by_degree) {
      if (seen_rcm[start]) continue;
      seen_rcm[start] = 1;
      size_t head = rcm.size();
      rcm.push_back(start);
      while (head < rcm.size()) {
        const int v = rcm[head++];
        for (int u : adjacent[v]) {
          if (seen_rcm[u]) continue;
          seen_rcm[u] = 1;
          rcm.push_back(u);
        }
      }
    }
    order.assign(rcm.rbegin(), rcm.rend());
  }
  // Offsets: E blocks, then F blocks.
  e_vars_.clear();
  f_vars_.clear();
  dim_ = 0;
  ambient_dim_ = 0;
  int nplus = 0;
  int ndiag = 0;
  for (int v : order) {
    if (vars_[v].e) {
      vars_[v].offset = dim_;
      dim_ += vars_[v].tangent;
      e_vars_.push_back(v);
    }
  }
  dim_e_ = dim_;
  for (int v : order) {
    Var& var = vars_[v];
    if (!var.e) {
      var.offset = dim_;
      dim_ += var.tangent;
      f_vars_.push_back(v);
    }
    var.ambient = ambient_dim_;
    ambient_dim_ += var.size;
    if (var.manifold != nullptr) {
      var.plus_jac = nplus;
      nplus += var.size * var.tangent;
    }
    var.block_diag = ndiag;
    ndiag += var.tangent * var.tangent;
  }
  // Jacobian cells, per factor its E cell first.
  int njac = 0;
  std::vector<int> e_index(vars_.size(), -1);
  for (size_t i = 0; i < e_vars_.size(); ++i)
    e_index[e_vars_[i]] = static_cast<int>(i);
  cells_.clear();
  f_cells_.clear();
  for (size_t fi = 0; fi < factors_.size(); ++fi) {
    Factor& f = factors_[fi];
    f.cell = static_cast<int>(cells_.size());
    for (int pass = 0; pass < 2; ++pass) {
      for (int k = f.first; k < f.first + f.count; ++k) {
        Param& p = params_[k];
        if (p.var < 0 || vars_[p.var].e != (pass == 0)) continue;
        const Var& v = vars_[p.var];
        p.jac = njac;
        Cell c;
        c.jac = njac;
        c.row = f.row;
        c.rows = f.rows;
        c.cols = v.tangent;
        c.kind = KindOf(f.rows, v.tangent);
        c.var = p.var;
        c.x = v.e ? -1 : v.offset - dim_e_;
        c.factor = static_cast<int>(fi);
        njac += f.rows * v.tangent;
        if (v.e) {
          if (f.has_e) {
            *error = "two eliminated blocks in one factor";
            return false;
          }
          f.has_e = true;
        } else {
          f.has_f = true;
          f_cells_.push_back(c);
        }
        cells_.push_back(c);
      }
    }
    f.cells = static_cast<int>(cells_.size()) - f.cell;
  }
  e_first_.assign(e_vars_.size() + 1, 0);
  for (const Factor& f : factors_) {
    if (f.has_e && f.has_f) ++e_first_[e_index[cells_[f.cell].var] + 1];
  }
  for (size_t i = 0; i < e_vars_.size(); ++i) e_first_[i + 1] += e_first_[i];
  e_cells_.assign(e_first_.back(), Cell());
  e_f_first_.assign(e_cells_.size() + 1, 0);
  int max_e_rows = 0;
  {
    // Two passes in factor order (sequential reads): the E cells and their
    // F cell counts, then the F cells.
    std::vector<int> at(e_first_.begin(), e_first_.end() - 1);
    for (const Factor& f : factors_) {
      if (f.has_e && f.has_f) {
        const Cell& c = cells_[f.cell];
        const int a = at[e_index[c.var]]++;
        e_cells_[a] = c;
        e_f_first_[a + 1] = f.cells - 1;
        max_e_rows = std::max(max_e_rows, c.rows);
      }
    }
    for (size_t a = 0; a < e_cells_.size(); ++a)
      e_f_first_[a + 1] += e_f_first_[a];
    e_f_cells_.resize(e_f_first_.back());
    std::copy(e_first_.begin(), e_first_.end() - 1, at.begin());
    for (const Factor& f : factors_) {
      if (f.has_e && f.has_f) {
        const int a = at[e_index[cells_[f.cell].var]]++;
        std::copy(cells_.begin() + f.cell + 1,
                  cells_.begin() + f.cell + f.cells,
                  e_f_cells_.begin() + e_f_first_[a]);
      }
    }
  }
  // The fused path's E blocks: 3-D, every coupling factor a pair of a
  // 3 x 3 E cell and one 3 x 6 F cell, stored E first.
  pair_e_.clear();
  pair_first_.assign(1, 0);
  pair_obs_.clear();
  e_generic_.clear();
  std::vector<char> paired(factors_.size(), 0);
  size_t max_obs = 0;
  for (size_t i = 0; i < e_vars_.size(); ++i) {
    bool pair = vars_[e_vars_[i]].tangent == 3;
    for (int a = e_first_[i]; pair && a < e_first_[i + 1]; ++a) {
      const Cell& e = e_cells_[a];
      const Factor& f = factors_[e.factor];
      pair = f.cells == 2 && e.kind == k3x3 &&
             cells_[f.cell + 1].kind == k3x6 &&
             cells_[f.cell + 1].jac == e.jac + 9;
    }
    if (!pair || e_first_[i] == e_first_[i + 1]) {
      e_generic_.push_back(static_cast<int>(i));
      continue;
    }
    pair_e_.push_back(static_cast<int>(i));
    for (int a = e_first_[i]; a < e_first_[i + 1]; ++a) {
      const Cell& e = e_cells_[a];
      paired[e.factor] = 1;
      pair_obs_.push_back(
          PairObs{e.jac, cells_[factors_[e.factor].cell + 1].x});
    }
    pair_first_.push_back(static_cast<int>(pair_obs_.size()));
    max_obs =
        std::max(max_obs, static_cast<size_t>(e_first_[i + 1] - e_first_[i]));
  }
  pair_z_.assign(3 * max_obs, 0.0);
  f_generic_.clear();
  generic_rows_.clear();
  for (size_t fi = 0; fi < factors_.size(); ++fi) {
    const Factor& f = factors_[fi];
    if (!f.has_f || paired[fi]) continue;
    generic_rows_.emplace_back(f.row, f.rows);
    for (int c = f.cell; c < f.cell + f.cells; ++c)
      if (cells_[c].x >= 0) f_generic_.push_back(cells_[c]);
  }
  residuals_.assign(rows_, 0.0);
  candidate_residuals_.assign(rows_, 0.0);
  // Neither zeroed nor shrunk: every entry is written by its factor's
  // evaluation before it is read (a cost writes every Jacobian entry asked
  // for; Ceres checks that on its own path). Zeroing it, or the tail that a
  // resize after a smaller stage zeroes, was ~1 % of the step (issue #8).
  if (jac_.size() < static_cast<size_t>(njac)) jac_.resize(njac);
  if (spare_jac_.size() < static_cast<size_t>(njac)) spare_jac_.resize(njac);
  spare_residuals_.assign(rows_, 0.0);
  plus_jac_.assign(nplus, 0.0);
  scratch_.assign(std::max(scratch_size_, 1), 0.0);
  jac_ptrs_.assign(params_.size(), nullptr);
  gradient_.assign(dim_, 0.0);
  diagonal_.assign(dim_, 0.0);
  damping_.assign(dim_, 0.0);
  block_diag_.assign(ndiag, 0.0);
  inverse_.assign(ndiag, 0.0);
  rows_a_.assign(rows_, 0.0);
  rows_b_.assign(std::max(max_e_rows, 1), 0.0);  // one E cell's rows
  step_.assign(dim_, 0.0);
  const int dim_f = dim_ - dim_e_;
  reduced_rhs_.assign(dim_f, 0.0);
  cg_r_.assign(dim_f, 0.0);
  cg_z_.assign(dim_f, 0.0);
  cg_p_.assign(dim_f, 0.0);
  cg_q_.assign(dim_f, 0.0);
  cg_x_.assign(dim_f, 0.0);
  if (exact_) {
    // Per block the first column its rows reach: the smallest offset among
    // the blocks it shares a factor with (itself included).
    std::vector<int> first_col(vars_.size());
    for (size_t v = 0; v < vars_.size(); ++v) first_col[v] = vars_[v].offset;
    for (const Factor& f : factors_) {
      int lowest = dim_;
      for (int c = f.cell; c < f.cell + f.cells; ++c)
        lowest = std::min(lowest, vars_[cells_[c].var].offset);
      for (int c = f.cell; c < f.cell + f.cells; ++c)
        first_col[cells_[c].var] = std::min(first_col[cells_[c].var], lowest);
    }
    env_first_.assign(dim_, 0);
    env_off_.assign(dim_ + 1, 0);
    for (const Var& v : vars_)
      for (int i = 0; i < v.tangent; ++i)
        env_first_[v.offset + i] = first_col[&v - vars_.data()];
    for (int i = 0; i < dim_; ++i)
      env_off_[i + 1] = env_off_[i] + (i - env_first_[i] + 1);
    env_jtj_.assign(env_off_[dim_], 0.0);
    env_l_.assign(env_off_[dim_], 0.0);
  }
  BuildChains();
  return true;
}

void SchurLm::BuildChains() {
  pc_dim_ = 0;
  pc_vars_.clear();
  pc_pairs_.clear();
  // (Build has just made vars_: every pc_row is -1.)
  if (exact_ || !chain_preconditioner_) return;
  // The F blocks of a chain, chain by chain, each in frame order (f_vars_
  // is in program order, which breaks ties).
  std::vector<int> chained;
  for (int fv : f_vars_)
    if (vars_[fv].chain >= 0) chained.push_back(fv);
  std::stable_sort(chained.begin(), chained.end(), [&](int a, int b) {
    const Var &va = vars_[a], &vb = vars_[b];
    return va.chain != vb.chain ? va.chain < vb.chain : va.frame < vb.frame;
  });
  for (size_t i = 0; i < chained.size();) {
    size_t j = i + 1;
    while (j < chained.size() &&
           vars_[chained[j]].chain == vars_[chained[i]].chain)
      ++j;
    if (j - i >= 2) {  // a chain of one block is its JACOBI block
      for (size_t k = i; k < j; ++k) {
        Var& v = vars_[chained[k]];
        v.pc_row = pc_dim_;
        pc_dim_ += v.tangent;
        pc_vars_.push_back(chained[k]);
      }
    }
    i = j;
  }
  if (pc_dim_ == 0) return;
  pc_index_.resize(pc_dim_);
  pc_first_.resize(pc_dim_);
  for (int pv : pc_vars_) {
    const Var& v = vars_[pv];
    for (int i = 0; i < v.tangent; ++i) {
      pc_index_[v.pc_row + i] = v.offset - dim_e_ + i;
      pc_first_[v.pc_row + i] = v.pc_row;
    }
  }
  // The envelope: per block the first row of the earliest block of its
  // chain that it shares a factor with; the pairs to assemble.
  for (const Factor& f : factors_) {
    for (int a = f.cell; a < f.cell + f.cells; ++a) {
      const Var& va = vars_[cells_[a].var];
      if (va.pc_row < 0) continue;
      for (int b = f.cell; b < f.cell + f.cells; ++b) {
        const Var& vb = vars_[cells_[b].var];
        if (vb.pc_row < 0 || vb.chain != va.chain || vb.pc_row >= va.pc_row)
          continue;
        for (int i = 0; i < va.tangent; ++i)
          pc_first_[va.pc_row + i] =
              std::min(pc_first_[va.pc_row + i], vb.pc_row);
        ChainPair p;
        p.jac_a = cells_[a].jac;
        p.jac_b = cells_[b].jac;
        p.rows = f.rows;
        p.ta = va.tangent;
        p.tb = vb.tangent;
        p.row_a = va.pc_row;
        p.row_b = vb.pc_row;
        pc_pairs_.push_back(p);
      }
    }
  }
  pc_off_.assign(pc_dim_ + 1, 0);
  for (int i = 0; i < pc_dim_; ++i)
    pc_off_[i + 1] = pc_off_[i] + (i - pc_first_[i] + 1);
  pc_l_.assign(pc_off_[pc_dim_], 0.0);
  pc_y_.assign(pc_dim_, 0.0);
}

bool SchurLm::FactorChains() {
  if (pc_dim_ == 0) return true;
  std::fill(pc_l_.begin(), pc_l_.end(), 0.0);
  double* L = pc_l_.data();
  // The blocks' own J^T J + D (lower triangles), then the pairs' J_a^T J_b.
  for (int pv : pc_vars_) {
    const Var& v = vars_[pv];
    const int t = v.tangent;
    const double* M = &block_diag_[v.block_diag];
    for (int i = 0; i < t; ++i) {
      const int row = v.pc_row + i;
      double* dst = L + pc_off_[row] + (v.pc_row - pc_first_[row]);
      for (int j = 0; j <= i; ++j) dst[j] = M[i * t + j];
      dst[i] += damping_[v.offset + i];
    }
  }
  for (const ChainPair& p : pc_pairs_) {
    AddCellProductToEnvelope(&jac_[p.jac_a],
                             p.ta,
                             &jac_[p.jac_b],
                             p.tb,
                             p.rows,
                             p.row_a,
                             p.row_b,
                             pc_first_.data(),
                             pc_off_.data(),
                             L);
  }
  return EnvelopeCholesky(pc_dim_, pc_first_.data(), pc_off_.data(), L);
}

bool SchurLm::EvaluateFixed(double* cost) {
  double total = 0.0;
  std::vector<double> r;
  for (const Window::Stage::Factor& sf : stage_.fixed) {
    r.resize(sf.cost->num_residuals());
    if (!sf.cost->Evaluate(&stage_.fixed_data[sf.first], r.data(), nullptr))
      return false;
    const double s =
        Eigen::Map<const Eigen::VectorXd>(r.data(), r.size()).squaredNorm();
    if (!std::isfinite(s)) return false;
    if (sf.loss != nullptr) {
      double rho[3];
      sf.loss->Evaluate(s, rho);
      total += 0.5 * rho[0];
    } else {
      total += 0.5 * s;
    }
  }
  *cost = total;
  return std::isfinite(total);
}

bool SchurLm::Evaluate(bool jacobians, double* cost_out) {
  if (jacobians) {
    for (const Var& v : vars_) {
      if (v.manifold != nullptr &&
          !v.manifold->PlusJacobian(v.data, &plus_jac_[v.plus_jac]))
        return false;
    }
  }
  double cost = 0.0;
  // A cost-only evaluation (a candidate) keeps residuals_, the linearised
  // iterate's, for the next step's model.
  std::vector<double>& out = jacobians ? residuals_ : candidate_residuals_;
  const size_t nfactors = factors_.size();
  for (size_t i = 0; i < nfactors; ++i) {
    const Factor& f = factors_[i];
    // The cost and loss objects are scattered over the heap (one of each per
    // factor, allocated as the window grew): ask for a later factor's ahead
    // of its call, or the vtable loads stall on memory (issue #8: most of
    // this loop's time). A prefetch changes no result.
    if (i + kPrefetchAhead < nfactors) {
      const Factor& ahead = factors_[i + kPrefetchAhead];
      __builtin_prefetch(ahead.cost);
      __builtin_prefetch(ahead.loss);
      __builtin_prefetch(ahead.tangent);
    }
    double* r = &out[f.row];
    double** jp = nullptr;
    if (jacobians) {
      int s = 0;
      for (int k = f.first; k < f.first + f.count; ++k) {
        const Param& p = params_[k];
        if (p.var < 0) {
          jac_ptrs_[k] = nullptr;
        } else if (vars_[p.var].manifold != nullptr && f.tangent == nullptr) {
          jac_ptrs_[k] = &scratch_[s];
          s += f.rows * vars_[p.var].size;
        } else {
          jac_ptrs_[k] = &jac_[p.jac];
        }
      }
      jp = &jac_ptrs_[f.first];
    }
    const bool evaluated =
        jacobians && f.tangent != nullptr
            ? f.tangent->EvaluateTangent(&param_data_[f.first], r, jp)
            : f.cost->Evaluate(&param_data_[f.first], r, jp);
    if (!evaluated) return false;
    if (jacobians && f.tangent == nullptr) {
      for (int k = f.first; k < f.first + f.count; ++k) {
        const Param& p = params_[k];
        if (p.var < 0 || vars_[p.var].manifold == nullptr) continue;
        const Var& v = vars_[p.var];
        AmbientToTangent(jac_ptrs_[k],
                         f.rows,
                         v.size,
                         &plus_jac_[v.plus_jac],
                         v.tangent,
                         &jac_[p.jac]);
      }
    }
    const double sq = ConstVecMap(r, f.rows).squaredNorm();
    if (!std::isfinite(sq)) return false;
    if (f.loss == nullptr) {
      cost += 0.5 * sq;
      continue;
    }
    double rho[3];
    f.loss->Evaluate(sq, rho);
    if (!std::isfinite(rho[0])) return false;
    cost += 0.5 * rho[0];
    if (!jacobians) continue;
    // Ceres' Corrector (Triggs et al., "Bundle adjustment: a modern
    // synthesis", section 4.3): J <- sqrt(rho') (I - alpha r r^T / |r|^2) J
    // and r <- sqrt(rho') / (1 - alpha) r.
    const double sqrt_rho1 = std::sqrt(rho[1]);
    double scaling = sqrt_rho1;
    double alpha_sq_norm = 0.0;
    if (sq != 0.0 && rho[2] > 0.0) {
      const double D = 1.0 + 2.0 * sq * rho[2] / rho[1];
      const double alpha = 1.0 - std::sqrt(D);
      scaling = sqrt_rho1 / (1.0 - alpha);
      alpha_sq_norm = alpha / sq;
    }
    // An inlier of a loss with rho' = 1 there (Huber, the common case):
    // nothing to scale (multiplying by 1 would change no bit).
    if (alpha_sq_norm == 0.0 && sqrt_rho1 == 1.0) continue;
    for (int c = f.cell; c < f.cell + f.cells; ++c) {
      const Cell& cell = cells_[c];
      double* J = &jac_[cell.jac];
      const int n = cell.rows * cell.cols;
      if (alpha_sq_norm == 0.0) {
        for (int i = 0; i < n; ++i) J[i] *= sqrt_rho1;
        continue;
      }
      for (int col = 0; col < cell.cols; ++col) {
        double rtj = 0.0;
        for (int row = 0; row < cell.rows; ++row)
          rtj += r[row] * J[row * cell.cols + col];
        for (int row = 0; row < cell.rows; ++row) {
          double& j = J[row * cell.cols + col];
          j = sqrt_rho1 * (j - alpha_sq_norm * r[row] * rtj);
        }
      }
    }
    VecMap(r, f.rows) *= scaling;
  }
  *cost_out = cost;
  return std::isfinite(cost);
}

bool SchurLm::Linearize(double* gradient_max) {
  // The exact path's envelope holds the diagonal blocks of J^T J too; the
  // CG path keeps them per block (the elimination and the preconditioner).
  std::fill(gradient_.begin(), gradient_.end(), 0.0);
  if (exact_) {
    AssembleEnvelope();
  } else {
    std::fill(block_diag_.begin(), block_diag_.end(), 0.0);
  }
  for (const Cell& c : cells_) {
    const Var& v = vars_[c.var];
    const double* J = &jac_[c.jac];
    MulTAdd(
        c.kind, J, c.rows, c.cols, &residuals_[c.row], &gradient_[v.offset]);
    if (!exact_) AddJtJ(c.kind, J, c.rows, c.cols, &block_diag_[v.block_diag]);
  }
  // The 3 x 6 cells added only the lower triangles; every other cell's
  // J^T J is symmetric bit for bit (the same products in the same order),
  // so the lower triangles hold the whole sums.
  if (!exact_) {
    for (const Var& v : vars_)
      MirrorLower(&block_diag_[v.block_diag], v.tangent);
  }
  bool finite = true;
  double g = 0.0;
  for (const Var& v : vars_) {
    for (int i = 0; i < v.tangent; ++i) {
      const int k = v.offset + i;
      const double d = exact_ ? env_jtj_[env_off_[k + 1] - 1]
                              : block_diag_[v.block_diag + i * v.tangent + i];
      diagonal_[v.offset + i] = d;
      finite =
          finite && std::isfinite(d) && std::isfinite(gradient_[v.offset + i]);
      g = std::max(g, std::abs(gradient_[v.offset + i]));
    }
  }
  *gradient_max = g;
  return finite;
}

void SchurLm::AssembleEnvelope() {
  std::fill(env_jtj_.begin(), env_jtj_.end(), 0.0);
  for (const Factor& f : factors_) {
    const int rows = f.rows;
    for (int a = f.cell; a < f.cell + f.cells; ++a) {
      const Cell& ca = cells_[a];
      const int oa = vars_[ca.var].offset;
      for (int b = f.cell; b < f.cell + f.cells; ++b) {
        const Cell& cb = cells_[b];
        const int ob = vars_[cb.var].offset;
        if (ob > oa) continue;  // the lower triangle only
        AddCellProductToEnvelope(&jac_[ca.jac],
                                 ca.cols,
                                 &jac_[cb.jac],
                                 cb.cols,
                                 rows,
                                 oa,
                                 ob,
                                 env_first_.data(),
                                 env_off_.data(),
                                 env_jtj_.data());
      }
    }
  }
}

bool SchurLm::ExactStep() {
  // The damped system's Cholesky factor over the envelope, row by row:
  // L(i, j) = (A(i, j) - sum_k L(i, k) L(j, k)) / L(j, j), k from the later
  // of the two rows' first columns.
  std::copy(env_jtj_.begin(), env_jtj_.end(), env_l_.begin());
  double* L = env_l_.data();
  for (int i = 0; i < dim_; ++i) L[env_off_[i + 1] - 1] += damping_[i];
  if (!EnvelopeCholesky(dim_, env_first_.data(), env_off_.data(), L))
    return false;
  // L L^T y = g, step = -y.
  std::copy(gradient_.begin(), gradient_.end(), step_.begin());
  EnvelopeSolve(dim_, env_first_.data(), env_off_.data(), L, step_.data());
  for (double& d : step_) {
    d = -d;
    if (!std::isfinite(d)) return false;
  }
  return true;
}

void SchurLm::SchurProduct(const double* x, double* y) {
  // z = F x over every factor with F blocks; on the E rows z -= E (E^T E +
  // D_E)^-1 E^T z; y = F^T z + D_F x (x, y over the F blocks). The
  // generic factors through the rows of z, the paired points' observations
  // fused per point (their z in pair_z_).
  const int dim_f = dim_ - dim_e_;
  for (int i = 0; i < dim_f; ++i) y[i] = damping_[dim_e_ + i] * x[i];
  double* z = rows_a_.data();
  for (const auto& [row, rows] : generic_rows_) ZeroSmall(z + row, rows);
  for (const Cell& c : f_generic_)
    MulAdd<1>(c.kind, &jac_[c.jac], c.rows, c.cols, x + c.x, z + c.row);
  double u[kMaxTangent], w[kMaxTangent];
  for (int i : e_generic_) {
    const Var& v = vars_[e_vars_[i]];
    ZeroSmall(u, v.tangent);
    for (int a = e_first_[i]; a < e_first_[i + 1]; ++a) {
      const Cell& c = e_cells_[a];
      MulTAdd(c.kind, &jac_[c.jac], c.rows, c.cols, z + c.row, u);
    }
    BlockApply<false>(&inverse_[v.block_diag], v.tangent, u, w);
    for (int a = e_first_[i]; a < e_first_[i + 1]; ++a) {
      const Cell& c = e_cells_[a];
      MulAdd<-1>(c.kind, &jac_[c.jac], c.rows, c.cols, w, z + c.row);
    }
  }
  for (const Cell& c : f_generic_)
    MulTAdd(c.kind, &jac_[c.jac], c.rows, c.cols, z + c.row, y + c.x);
  double* zp = pair_z_.data();
  for (size_t k = 0; k < pair_e_.size(); ++k) {
    const Var& v = vars_[e_vars_[pair_e_[k]]];
    Eigen::Vector3d ue = Eigen::Vector3d::Zero();
    const int begin = pair_first_[k], end = pair_first_[k + 1];
    for (int a = begin; a < end; ++a) {
      const PairObs& o = pair_obs_[a];
      const double* J = &jac_[o.jac];
      FixedVec<3> za(zp + 3 * (a - begin));
      za.noalias() = FixedCell<3, 6>(J + 9) * ConstFixedVec<6>(x + o.x);
      ue.noalias() += FixedCell<3, 3>(J).transpose() * za;
    }
    const Eigen::Vector3d we = FixedCell<3, 3>(&inverse_[v.block_diag]) * ue;
    for (int a = begin; a < end; ++a) {
      const PairObs& o = pair_obs_[a];
      const double* J = &jac_[o.jac];
      FixedVec<3> za(zp + 3 * (a - begin));
      za.noalias() -= FixedCell<3, 3>(J) * we;
      FixedVec<6>(y + o.x).noalias() += FixedCell<3, 6>(J + 9).transpose() * za;
    }
  }
}

bool SchurLm::ComputeStep(double radius, int* iterations) {
  *iterations = 0;
  const double lo = options_->min_lm_diagonal;
  const double hi = options_->max_lm_diagonal;
  for (int i = 0; i < dim_; ++i)
    damping_[i] = std::min(std::max(diagonal_[i], lo), hi) / radius;
  if (exact_) {
    *iterations = 1;
    return ExactStep();
  }
  // (J^T J + D) blocks inverted: the E blocks' for the elimination, the F
  // blocks' as the preconditioner (Ceres' JACOBI for ITERATIVE_SCHUR).
  // A chain's F blocks are preconditioned by the chain's factor instead.
  for (const Var& v : vars_) {
    if (v.pc_row >= 0) continue;
    const int t = v.tangent;
    double* m = &inverse_[v.block_diag];
    std::copy(
        &block_diag_[v.block_diag], &block_diag_[v.block_diag] + t * t, m);
    for (int i = 0; i < t; ++i) m[i * t + i] += damping_[v.offset + i];
    if (!InvertSpd(m, t)) return false;
  }
  if (!FactorChains()) return false;
  // Solve (J^T J + D) y = J^T r = g, then step = -y. With w_E = (E^T E +
  // D_E)^-1 g_E the reduced right-hand side is g_F - F^T E w_E.
  const int dim_f = dim_ - dim_e_;
  for (int i = 0; i < dim_f; ++i) reduced_rhs_[i] = gradient_[dim_e_ + i];
  for (size_t i = 0; i < e_vars_.size(); ++i) {
    const Var& v = vars_[e_vars_[i]];
    BlockApply<false>(&inverse_[v.block_diag],
                      v.tangent,
                      &gradient_[v.offset],
                      &step_[v.offset]);
    for (int a = e_first_[i]; a < e_first_[i + 1]; ++a) {
      const Cell& e = e_cells_[a];
      double* t = rows_b_.data();
      ZeroSmall(t, e.rows);
      // t = -J_E w_E; reduced_rhs += J_F^T t.
      MulAdd<-1>(e.kind, &jac_[e.jac], e.rows, e.cols, &step_[v.offset], t);
      for (int c = e_f_first_[a]; c < e_f_first_[a + 1]; ++c) {
        const Cell& fc = e_f_cells_[c];
        MulTAdd(
            fc.kind, &jac_[fc.jac], fc.rows, fc.cols, t, &reduced_rhs_[fc.x]);
      }
    }
  }
  // Preconditioned conjugate gradients on the Schur complement, ended as
  // Ceres' ConjugateGradientsSolver ends it for LM (the Nash-Sofer test with
  // q_tolerance eta, no residual test, the residual recomputed every 10
  // iterations).
  double* x = cg_x_.data();
  std::fill(cg_x_.begin(), cg_x_.end(), 0.0);
  if (dim_f > 0) {
    const ConstVecMap b(reduced_rhs_.data(), dim_f);
    VecMap r(cg_r_.data(), dim_f), z(cg_z_.data(), dim_f),
        p(cg_p_.data(), dim_f), q(cg_q_.data(), dim_f);
    VecMap xv(x, dim_f);
    r = b;  // x0 = 0
    if (b.norm() > 0.0) {
      double rho = 1.0;
      double Q0 = 0.0;
      const int max_it = std::max(1, options_->max_linear_solver_iterations);
      const int min_it = options_->min_linear_solver_iterations;
      for (int it = 1;; ++it) {
        *iterations = it;
        for (int fv : f_vars_) {
          const Var& v = vars_[fv];
          if (v.pc_row >= 0) continue;
          const int o = v.offset - dim_e_;
          BlockApply<false>(
              &inverse_[v.block_diag], v.tangent, &cg_r_[o], &cg_z_[o]);
        }
        if (pc_dim_ > 0) {
          for (int i = 0; i < pc_dim_; ++i) pc_y_[i] = cg_r_[pc_index_[i]];
          EnvelopeSolve(pc_dim_,
                        pc_first_.data(),
                        pc_off_.data(),
                        pc_l_.data(),
                        pc_y_.data());
          for (int i = 0; i < pc_dim_; ++i) cg_z_[pc_index_[i]] = pc_y_[i];
        }
        const double last_rho = rho;
        rho = r.dot(z);
        if (rho == 0.0 || !std::isfinite(rho)) {
          if (it == 1) return false;
          break;
        }
        if (it == 1) {
          p = z;
        } else {
          const double beta = rho / last_rho;
          if (beta == 0.0 || !std::isfinite(beta)) break;
          p = z + beta * p;
        }
        SchurProduct(p.data(), q.data());
        const double pq = p.dot(q);
        if (!(pq > 0.0) || !std::isfinite(pq)) {
          if (it == 1) return false;
          break;  // indefinite: the iterate so far
        }
        const double alpha = rho / pq;
        if (!std::isfinite(alpha)) break;
        xv += alpha * p;
        if (it % 10 == 0) {
          SchurProduct(x, q.data());
          r = b - q;
        } else {
          r -= alpha * q;
        }
        const double Q1 = -1.0 * xv.dot(b + r);
        const double zeta = it * (Q1 - Q0) / Q1;
        if (zeta < options_->eta && it >= min_it) break;
        Q0 = Q1;
        if (it >= max_it) break;
      }
    }
  }
  // Back substitution: y_E = w_E - (E^T E + D_E)^-1 E^T F y_F.
  for (size_t i = 0; i < e_vars_.size(); ++i) {
    const Var& v = vars_[e_vars_[i]];
    double u[kMaxTangent], w[kMaxTangent];
    ZeroSmall(u, v.tangent);
    for (int a = e_first_[i]; a < e_first_[i + 1]; ++a) {
      const Cell& e = e_cells_[a];
      double* t = rows_b_.data();
      ZeroSmall(t, e.rows);
      for (int c = e_f_first_[a]; c < e_f_first_[a + 1]; ++c) {
        const Cell& fc = e_f_cells_[c];
        MulAdd<1>(fc.kind, &jac_[fc.jac], fc.rows, fc.cols, x + fc.x, t);
      }
      MulTAdd(e.kind, &jac_[e.jac], e.rows, e.cols, t, u);
    }
    BlockApply<false>(&inverse_[v.block_diag], v.tangent, u, w);
    for (int j = 0; j < v.tangent; ++j) step_[v.offset + j] -= w[j];
  }
  for (int i = 0; i < dim_f; ++i) step_[dim_e_ + i] = x[i];
  for (double& d : step_) d = -d;
  for (double d : step_)
    if (!std::isfinite(d)) return false;
  return true;
}

void SchurLm::Plus(const double* x, const double* delta, double* out) const {
  for (const Var& v : vars_) {
    const double* xv = x + v.ambient;
    double* ov = out + v.ambient;
    const double* dv = delta + v.offset;
    if (v.manifold != nullptr) {
      v.manifold->Plus(xv, dv, ov);
    } else {
      for (int i = 0; i < v.size; ++i) ov[i] = xv[i] + dv[i];
    }
  }
}

void SchurLm::Store(const double* x) {
  for (const Var& v : vars_)
    std::copy(x + v.ambient, x + v.ambient + v.size, v.data);
}

void SchurLm::Load(double* x) const {
  for (const Var& v : vars_) std::copy(v.data, v.data + v.size, x + v.ambient);
}

void SchurLm::Solve(const std::vector<Key>& variable,
                    ceres::Solver::Summary* summary) {
  ceres::Solver::Summary& s = *summary;
  s = ceres::Solver::Summary();
  const double start = Now();
  s.minimizer_type = ceres::TRUST_REGION;
  s.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  s.linear_solver_type_given = options_->linear_solver_type;
  s.linear_solver_type_used = options_->linear_solver_type;
  s.preconditioner_type_given = options_->preconditioner_type;
  s.preconditioner_type_used =
      exact_ ? ceres::IDENTITY : options_->preconditioner_type;
  s.num_successful_steps = 0;
  s.num_unsuccessful_steps = 0;
  s.num_residual_evaluations = 0;
  s.num_jacobian_evaluations = 0;
  s.num_linear_solves = 0;
  s.preprocessor_time_in_seconds = 0.0;
  s.minimizer_time_in_seconds = 0.0;
  s.postprocessor_time_in_seconds = 0.0;
  s.total_time_in_seconds = 0.0;
  s.residual_evaluation_time_in_seconds = 0.0;
  s.jacobian_evaluation_time_in_seconds = 0.0;
  s.linear_solver_time_in_seconds = 0.0;
  std::string error;
  auto finish = [&](ceres::TerminationType type, const std::string& message) {
    s.termination_type = type;
    s.message = message;
    s.total_time_in_seconds = Now() - start;
  };
  if (!SchurLmSupports(*options_, &error)) {
    finish(ceres::FAILURE, "SchurLm: " + error);
    return;
  }
  if (!Build(variable, &error)) {
    finish(ceres::FAILURE, "SchurLm: " + error);
    return;
  }
  fixed_cost_ = 0.0;
  if (fixed_factors_ && !EvaluateFixed(&fixed_cost_)) {
    finish(ceres::FAILURE, "SchurLm: the fixed cost could not be evaluated");
    return;
  }
  s.fixed_cost = fixed_cost_;
  s.num_parameter_blocks = static_cast<int>(vars_.size());
  s.num_parameters = ambient_dim_;
  s.num_effective_parameters = dim_;
  s.num_residual_blocks = static_cast<int>(factors_.size());
  s.num_residuals = rows_;
  s.num_parameter_blocks_reduced = s.num_parameter_blocks;
  s.num_parameters_reduced = s.num_parameters;
  s.num_effective_parameters_reduced = s.num_effective_parameters;
  s.num_residual_blocks_reduced = s.num_residual_blocks;
  s.num_residuals_reduced = s.num_residuals;
  s.preprocessor_time_in_seconds = Now() - start;
  if (vars_.empty()) {
    s.initial_cost = s.final_cost = fixed_cost_;
    s.num_successful_steps = s.num_unsuccessful_steps = -1;
    finish(ceres::CONVERGENCE, "No variable blocks in the stage.");
    return;
  }
  const double minimizer_start = Now();
  std::vector<double>& x = x_;
  std::vector<double>& initial = initial_;
  std::vector<double>& candidate = candidate_;
  x.resize(ambient_dim_);
  candidate.resize(ambient_dim_);
  Load(x.data());
  initial = x;

  double cost = 0.0;
  double gradient_max = 0.0;
  // With first_candidate_jacobians_ the first step's candidate is evaluated
  // with its Jacobians (below; SchurLmSolve). `speculated`: jac_ and
  // residuals_ hold the candidate's (the iterate's are in spare_jac_ and
  // spare_residuals_).
  bool speculated = false;
  auto swap_spares = [&]() {
    jac_.swap(spare_jac_);
    residuals_.swap(spare_residuals_);
    speculated = !speculated;
  };
  auto unspeculate = [&]() {
    if (speculated) swap_spares();
  };
  // Residuals, Jacobian, gradient and J^T J blocks at the blocks' values
  // (the Jacobians already evaluated if the step taken was speculated).
  auto linearize = [&]() {
    const double t = Now();
    bool ok = true;
    if (speculated) {
      speculated = false;  // spare_jac_ is free again
    } else {
      ok = Evaluate(true, &cost);
      ++s.num_jacobian_evaluations;
    }
    ok = ok && Linearize(&gradient_max);
    s.jacobian_evaluation_time_in_seconds += Now() - t;
    return ok;
  };
  double t0 = 0.0;
  if (!linearize()) {
    finish(ceres::FAILURE, "Initial residual and Jacobian evaluation failed.");
    Store(initial.data());
    return;
  }
  s.initial_cost = cost + fixed_cost_;
  double radius = options_->initial_trust_region_radius;
  double decrease_factor = 2.0;
  double x_norm = ConstVecMap(x.data(), ambient_dim_).norm();
  int consecutive_invalid = 0;

  // Runs the callbacks on `it`; false (with the termination set) if one
  // ends the solve.
  auto callbacks = [&](const ceres::IterationSummary& it) {
    s.iterations.push_back(it);
    for (ceres::IterationCallback* cb : options_->callbacks) {
      const ceres::CallbackReturnType r = (*cb)(it);
      if (r == ceres::SOLVER_TERMINATE_SUCCESSFULLY) {
        s.termination_type = ceres::USER_SUCCESS;
        s.message = "User callback returned SOLVER_TERMINATE_SUCCESSFULLY.";
        return false;
      }
      if (r == ceres::SOLVER_ABORT) {
        s.termination_type = ceres::USER_FAILURE;
        s.message = "User callback returned SOLVER_ABORT.";
        return false;
      }
    }
    return true;
  };
  auto end = [&]() {
    s.final_cost = cost + fixed_cost_;
    s.minimizer_time_in_seconds = Now() - minimizer_start;
    s.total_time_in_seconds = Now() - start;
    if (s.termination_type == ceres::FAILURE) Store(initial.data());
  };

  ceres::IterationSummary it0;
  it0.iteration = 0;
  it0.step_is_valid = true;
  it0.step_is_successful = true;
  it0.cost = cost + fixed_cost_;
  it0.gradient_max_norm = gradient_max;
  it0.trust_region_radius = radius;
  it0.eta = options_->eta;
  ++s.num_successful_steps;
  if (!callbacks(it0)) {
    end();
    return;
  }
  if (gradient_max <= options_->gradient_tolerance) {
    s.termination_type = ceres::CONVERGENCE;
    s.message = "Gradient tolerance reached.";
    end();
    return;
  }
  if (options_->max_num_iterations <= 0) {
    s.termination_type = ceres::NO_CONVERGENCE;
    s.message = "Maximum number of iterations reached.";
    end();
    return;
  }
  for (int iteration = 1;; ++iteration) {
    ceres::IterationSummary it;
    it.iteration = iteration;
    it.eta = options_->eta;
    int cg = 0;
    t0 = Now();
    bool valid = ComputeStep(radius, &cg);
    s.linear_solver_time_in_seconds += Now() - t0;
    ++s.num_linear_solves;
    it.linear_solver_iterations = cg;
    // Model cost change -(r^T J d + |J d|^2 / 2).
    double model_change = 0.0;
    if (valid) {
      for (const Factor& f : factors_) {
        double* m = &rows_a_[f.row];
        ZeroSmall(m, f.rows);
        for (int c = f.cell; c < f.cell + f.cells; ++c) {
          const Cell& cell = cells_[c];
          MulAdd<1>(cell.kind,
                    &jac_[cell.jac],
                    cell.rows,
                    cell.cols,
                    &step_[vars_[cell.var].offset],
                    m);
        }
        const ConstVecMap mv(m, f.rows), rv(&residuals_[f.row], f.rows);
        model_change -= mv.dot(rv + 0.5 * mv);
      }
      valid = model_change > 0.0 && std::isfinite(model_change);
    }
    bool successful = false;
    double candidate_cost = std::numeric_limits<double>::max();
    if (!valid) {
      if (++consecutive_invalid >=
          options_->max_num_consecutive_invalid_steps) {
        s.termination_type = ceres::FAILURE;
        s.message =
            "Number of consecutive invalid steps more than "
            "Solver::Options::max_num_consecutive_invalid_steps.";
        end();
        return;
      }
      radius /= decrease_factor;
      decrease_factor *= 2.0;
      it.step_is_valid = false;
      it.cost = cost + fixed_cost_;
      it.cost_change = 0.0;
    } else {
      consecutive_invalid = 0;
      it.step_is_valid = true;
      Plus(x.data(), step_.data(), candidate.data());
      Store(candidate.data());
      double c = 0.0;
      bool ok = false;
      if (iteration == 1 && first_candidate_jacobians_) {
        t0 = Now();
        swap_spares();
        ok = Evaluate(true, &c);
        s.jacobian_evaluation_time_in_seconds += Now() - t0;
        ++s.num_jacobian_evaluations;
        // A candidate whose Jacobians cannot be evaluated is judged by its
        // cost alone, as without the speculation.
        if (!ok) unspeculate();
      }
      if (!speculated) {
        t0 = Now();
        ok = Evaluate(false, &c);
        s.residual_evaluation_time_in_seconds += Now() - t0;
        ++s.num_residual_evaluations;
      }
      if (ok) candidate_cost = c;
      double step_norm = 0.0;
      for (int i = 0; i < ambient_dim_; ++i)
        step_norm += (candidate[i] - x[i]) * (candidate[i] - x[i]);
      step_norm = std::sqrt(step_norm);
      it.step_norm = step_norm;
      it.cost_change = cost - candidate_cost;
      if (step_norm <= options_->parameter_tolerance *
                           (x_norm + options_->parameter_tolerance)) {
        unspeculate();
        Store(x.data());
        s.termination_type = ceres::CONVERGENCE;
        s.message = "Parameter tolerance reached.";
        end();
        return;
      }
      if (std::abs(it.cost_change) <=
          options_->function_tolerance * std::abs(cost)) {
        unspeculate();
        Store(x.data());
        s.termination_type = ceres::CONVERGENCE;
        s.message = "Function tolerance reached.";
        end();
        return;
      }
      it.relative_decrease = (cost - candidate_cost) / model_change;
      successful = it.relative_decrease > options_->min_relative_decrease;
      if (successful) {
        x = candidate;
        x_norm = ConstVecMap(x.data(), ambient_dim_).norm();
        cost = candidate_cost;
        const double q = 2.0 * it.relative_decrease - 1.0;
        radius = std::min(options_->max_trust_region_radius,
                          radius / std::max(1.0 / 3.0, 1.0 - q * q * q));
        decrease_factor = 2.0;
        it.cost = cost + fixed_cost_;
      } else {
        unspeculate();
        Store(x.data());
        radius /= decrease_factor;
        decrease_factor *= 2.0;
        it.cost = candidate_cost + fixed_cost_;
      }
    }
    it.step_is_successful = successful;
    it.trust_region_radius = radius;
    successful ? ++s.num_successful_steps : ++s.num_unsuccessful_steps;
    // The callbacks before the Jacobian at the new iterate, which a solve
    // they end never uses.
    if (!callbacks(it)) {
      end();
      return;
    }
    if (iteration >= options_->max_num_iterations) {
      s.termination_type = ceres::NO_CONVERGENCE;
      s.message = "Maximum number of iterations reached.";
      end();
      return;
    }
    if (successful) {
      if (!linearize()) {
        s.termination_type = ceres::FAILURE;
        s.message = "Residual and Jacobian evaluation failed.";
        end();
        return;
      }
      if (gradient_max <= options_->gradient_tolerance) {
        s.termination_type = ceres::CONVERGENCE;
        s.message = "Gradient tolerance reached.";
        end();
        return;
      }
    }
    if (radius < options_->min_trust_region_radius) {
      s.termination_type = ceres::CONVERGENCE;
      s.message = "Minimum trust region radius reached.";
      end();
      return;
    }
  }
}

}  // namespace

bool SchurLmSupports(const ceres::Solver::Options& options, std::string* why) {
  std::string reason;
  if (options.minimizer_type != ceres::TRUST_REGION) {
    reason = "only the trust-region minimiser";
  } else if (options.trust_region_strategy_type != ceres::LEVENBERG_MARQUARDT) {
    reason = "only Levenberg-Marquardt";
  } else if (options.use_nonmonotonic_steps) {
    reason = "no non-monotonic steps";
  } else if (options.use_inner_iterations) {
    reason = "no inner iterations";
  } else if (!IsExact(options.linear_solver_type) &&
             (options.linear_solver_type != ceres::ITERATIVE_SCHUR ||
              options.preconditioner_type != ceres::JACOBI ||
              options.use_explicit_schur_complement)) {
    reason =
        "only ITERATIVE_SCHUR with JACOBI (implicit) or an exact linear "
        "solver";
  } else if (!(options.initial_trust_region_radius > 0.0)) {
    reason = "a positive initial trust-region radius";
  }
  if (why != nullptr) *why = reason;
  return reason.empty();
}

struct SchurLmWorkspace::Impl {
  SchurLm lm;
};

SchurLmWorkspace::SchurLmWorkspace() : impl_(std::make_unique<Impl>()) {}
SchurLmWorkspace::~SchurLmWorkspace() = default;

void SchurLmSolve(const ceres::Solver::Options& options,
                  Window* window,
                  const std::vector<Key>& variable,
                  ceres::Solver::Summary* summary,
                  bool fixed_factors,
                  SchurLmWorkspace* workspace,
                  bool first_candidate_jacobians,
                  bool chain_preconditioner) {
  // Buffers of this solve alone only when the caller passes none.
  std::unique_ptr<SchurLmWorkspace> local;
  if (workspace == nullptr) {
    local = std::make_unique<SchurLmWorkspace>();
    workspace = local.get();
  }
  SchurLm& lm = workspace->impl_->lm;
  lm.Reset(options,
           window,
           fixed_factors,
           first_candidate_jacobians,
           chain_preconditioner);
  lm.Solve(variable, summary);
}

}  // namespace dynojepp

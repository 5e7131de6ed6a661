#include "dynojepp/graph/marginalizer.h"

#include <algorithm>
#include <map>
#include <set>
#include <utility>

#include "Eigen/Eigenvalues"
#include "ceres/jet.h"
#include "dynojepp/geometry/se3.h"
#include "dynojepp/geometry/se3_manifold.h"

namespace dynojepp {
namespace {

using MatrixRM =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// A = d Minus(x [+] d, x0) / d d at d = 0 (tangent x tangent).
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

}  // namespace

MarginalPriorFactor::MarginalPriorFactor(std::vector<BlockSpec> blocks,
                                         Eigen::MatrixXd J,
                                         Eigen::VectorXd r0)
    : blocks_(std::move(blocks)), J_(std::move(J)), r0_(std::move(r0)) {
  int offset = 0;
  for (const BlockSpec& b : blocks_) {
    mutable_parameter_block_sizes()->push_back(b.size);
    tangent_offsets_.push_back(offset);
    offset += b.tangent_size;
  }
  set_num_residuals(static_cast<int>(r0_.size()));
}

bool MarginalPriorFactor::Evaluate(double const* const* parameters,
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
  std::vector<ceres::ResidualBlockId> touching;
  for (const Key& key : marg) {
    for (ceres::ResidualBlockId id : window->FactorsOf(key))
      touching.push_back(id);
  }
  window->SortByInsertion(&touching);
  std::vector<ceres::ResidualBlockId> blanket;
  for (ceres::ResidualBlockId id : touching) {
    const FactorInfo* f = window->Factor(id);
    if (f != nullptr && f->owner == Module::kEstimation && !f->directed) {
      blanket.push_back(id);
    } else {
      ++rep.num_dropped_factors;
    }
  }

  // Blocks of M that no blanket factor couples to each other (typically the
  // points) are eliminated first, one at a time, as in a Schur-complement
  // solver: H_RR -= H_Re H_ee^+ H_eR. The rest of M (poses, motions) is then
  // eliminated densely. Both steps together are the Schur complement of M.
  std::vector<Key> order_m, order_k;
  std::set<Key> kept, independent;
  std::map<Key, std::vector<ceres::ResidualBlockId>> factors_of;
  for (ceres::ResidualBlockId id : blanket) {
    for (const Key& key : window->Factor(id)->keys)
      factors_of[key].push_back(id);
  }
  {
    // Greedy independent set, smallest blocks first.
    std::vector<Key> candidates;
    for (const Key& key : marg) {
      if (!window->IsConstant(key)) candidates.push_back(key);
    }
    std::stable_sort(
        candidates.begin(), candidates.end(), [&](const Key& x, const Key& y) {
          return window->Find(x)->tangent_size < window->Find(y)->tangent_size;
        });
    std::set<Key> blocked;
    for (const Key& key : candidates) {
      if (blocked.count(key)) {
        order_m.push_back(key);
        continue;
      }
      independent.insert(key);
      for (ceres::ResidualBlockId id : factors_of[key]) {
        for (const Key& other : window->Factor(id)->keys) {
          if (other != key && marg.count(other)) blocked.insert(other);
        }
      }
    }
  }
  for (ceres::ResidualBlockId id : blanket) {
    for (const Key& key : window->Factor(id)->keys) {
      if (marg.count(key) == 0 && !window->IsConstant(key) &&
          kept.insert(key).second) {
        order_k.push_back(key);
      }
    }
  }
  std::sort(order_m.begin(), order_m.end());
  std::sort(order_k.begin(), order_k.end());
  std::map<Key, int> offset;  // into the reduced system [M \ E, K]
  int dim = 0;
  for (const Key& key : order_m) {
    offset[key] = dim;
    dim += window->Find(key)->tangent_size;
  }
  const int dim_m = dim;
  for (const Key& key : order_k) {
    offset[key] = dim;
    dim += window->Find(key)->tangent_size;
  }
  const int dim_k = dim - dim_m;
  int dim_e = 0;
  for (const Key& key : independent) dim_e += window->Find(key)->tangent_size;

  // Linearise one factor: residual and tangent Jacobians (nullptr for
  // constant blocks).
  const ceres::Problem& problem = window->problem();
  struct Linearized {
    Eigen::VectorXd r;
    std::vector<MatrixRM> J;  // empty matrix for a constant block
  };
  auto linearize = [&](ceres::ResidualBlockId id, Linearized* lin) {
    const FactorInfo& f = *window->Factor(id);
    const int rows =
        problem.GetCostFunctionForResidualBlock(id)->num_residuals();
    lin->J.assign(f.keys.size(), MatrixRM());
    std::vector<double*> ptrs(f.keys.size(), nullptr);
    for (size_t b = 0; b < f.keys.size(); ++b) {
      if (window->IsConstant(f.keys[b])) continue;
      lin->J[b].resize(rows, window->Find(f.keys[b])->tangent_size);
      ptrs[b] = lin->J[b].data();
    }
    lin->r.resize(rows);
    double cost = 0.0;
    return problem.EvaluateResidualBlock(
        id, /*apply_loss_function=*/true, &cost, lin->r.data(), ptrs.data());
  };

  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(dim, dim);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(dim);
  const double eps = options_.relative_eigenvalue_threshold;
  // Factors touching an independent block are handled with that block.
  std::set<ceres::ResidualBlockId> with_independent;
  for (const Key& e : independent) {
    for (ceres::ResidualBlockId id : factors_of[e]) with_independent.insert(id);
  }
  Linearized lin;
  for (ceres::ResidualBlockId id : blanket) {
    if (with_independent.count(id)) continue;
    if (!linearize(id, &lin)) {
      if (error) *error = "marginalize: a blanket factor failed to evaluate";
      return false;
    }
    const FactorInfo& f = *window->Factor(id);
    for (size_t a = 0; a < f.keys.size(); ++a) {
      if (lin.J[a].size() == 0) continue;
      const int oa = offset.at(f.keys[a]);
      g.segment(oa, lin.J[a].cols()) += lin.J[a].transpose() * lin.r;
      for (size_t b = 0; b < f.keys.size(); ++b) {
        if (lin.J[b].size() == 0) continue;
        H.block(oa, offset.at(f.keys[b]), lin.J[a].cols(), lin.J[b].cols()) +=
            lin.J[a].transpose() * lin.J[b];
      }
    }
  }
  for (const Key& e : independent) {
    const int te = window->Find(e)->tangent_size;
    Eigen::MatrixXd Hee = Eigen::MatrixXd::Zero(te, te);
    Eigen::VectorXd ge = Eigen::VectorXd::Zero(te);
    std::map<Key, Eigen::MatrixXd> Hre;  // H_{r e} for each other block r
    for (ceres::ResidualBlockId id : factors_of[e]) {
      if (!linearize(id, &lin)) {
        if (error) *error = "marginalize: a blanket factor failed to evaluate";
        return false;
      }
      const FactorInfo& f = *window->Factor(id);
      size_t ie = 0;
      while (f.keys[ie] != e) ++ie;
      Hee += lin.J[ie].transpose() * lin.J[ie];
      ge += lin.J[ie].transpose() * lin.r;
      for (size_t a = 0; a < f.keys.size(); ++a) {
        if (a == ie || lin.J[a].size() == 0) continue;
        const int oa = offset.at(f.keys[a]);
        g.segment(oa, lin.J[a].cols()) += lin.J[a].transpose() * lin.r;
        Eigen::MatrixXd& hre = Hre[f.keys[a]];
        if (hre.size() == 0) hre = Eigen::MatrixXd::Zero(lin.J[a].cols(), te);
        hre += lin.J[a].transpose() * lin.J[ie];
        for (size_t b = 0; b < f.keys.size(); ++b) {
          if (b == ie || lin.J[b].size() == 0) continue;
          H.block(oa, offset.at(f.keys[b]), lin.J[a].cols(), lin.J[b].cols()) +=
              lin.J[a].transpose() * lin.J[b];
        }
      }
    }
    const Eigen::MatrixXd Hee_inv = PseudoInverse(Hee, eps);
    const Eigen::VectorXd Hee_inv_ge = Hee_inv * ge;
    for (const auto& [ra, hra] : Hre) {
      const int oa = offset.at(ra);
      const Eigen::MatrixXd hra_inv = hra * Hee_inv;
      g.segment(oa, hra.rows()) -= hra * Hee_inv_ge;
      for (const auto& [rb, hrb] : Hre) {
        H.block(oa, offset.at(rb), hra.rows(), hrb.rows()) -=
            hra_inv * hrb.transpose();
      }
    }
  }

  // Dense Schur complement of the rest of M onto K.
  Eigen::MatrixXd Hs;
  Eigen::VectorXd gs;
  if (dim_k > 0) {
    if (dim_m > 0) {
      const Eigen::MatrixXd Hmm_inv =
          PseudoInverse(0.5 * (H.topLeftCorner(dim_m, dim_m) +
                               H.topLeftCorner(dim_m, dim_m).transpose()),
                        eps);
      const Eigen::MatrixXd Hkm = H.bottomLeftCorner(dim_k, dim_m);
      Hs = H.bottomRightCorner(dim_k, dim_k) - Hkm * Hmm_inv * Hkm.transpose();
      gs = g.tail(dim_k) - Hkm * (Hmm_inv * g.head(dim_m));
    } else {
      Hs = H.bottomRightCorner(dim_k, dim_k);
      gs = g.tail(dim_k);
    }
    Hs = (0.5 * (Hs + Hs.transpose())).eval();
  }

  // Factor H* = U S U^T into the prior's square root.
  std::vector<MarginalPriorFactor::BlockSpec> specs;
  Eigen::MatrixXd Jp;
  Eigen::VectorXd r0;
  if (dim_k > 0) {
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Hs);
    const Eigen::VectorXd& l = es.eigenvalues();
    rep.min_eigenvalue = l.minCoeff();
    rep.max_eigenvalue = l.maxCoeff();
    std::vector<int> keep;
    for (int i = 0; i < l.size(); ++i) {
      if (rep.max_eigenvalue > 0.0 && l[i] > eps * rep.max_eigenvalue) {
        keep.push_back(i);
      }
    }
    Jp.resize(keep.size(), dim_k);
    r0.resize(keep.size());
    for (size_t row = 0; row < keep.size(); ++row) {
      const double s = std::sqrt(l[keep[row]]);
      const Eigen::VectorXd u = es.eigenvectors().col(keep[row]);
      Jp.row(row) = s * u.transpose();
      r0[row] = u.dot(gs) / s;
    }
    for (const Key& key : order_k) {
      const BlockInfo& info = *window->Find(key);
      MarginalPriorFactor::BlockSpec spec;
      spec.size = info.size;
      spec.tangent_size = info.tangent_size;
      spec.manifold = info.manifold;
      spec.x0.assign(info.data, info.data + info.size);
      specs.push_back(std::move(spec));
    }
    rep.marginal_hessian = std::move(Hs);
  }

  rep.num_marginalized_blocks = static_cast<int>(marg.size());
  rep.num_kept_blocks = static_cast<int>(order_k.size());
  rep.num_blanket_factors = static_cast<int>(blanket.size());
  rep.marginalized_dim = dim_m + dim_e;
  rep.kept_dim = dim_k;
  rep.prior_rank = static_cast<int>(r0.size());

  // Replace M and its factors by the prior.
  for (const Key& key : marg) window->RemoveBlock(key);
  if (rep.prior_rank > 0) {
    rep.prior = window->AddFactor(
        Module::kEstimation,
        new MarginalPriorFactor(std::move(specs), std::move(Jp), std::move(r0)),
        nullptr,
        order_k);
  }
  return true;
}

}  // namespace dynojepp

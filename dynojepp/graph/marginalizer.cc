#include "dynojepp/graph/marginalizer.h"

#include <algorithm>
#include <cmath>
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

struct Marginalizer::Prior {
  std::vector<Key> kept;  // the prior's blocks, in order
  std::vector<MarginalPriorFactor::BlockSpec> specs;
  Eigen::MatrixXd J;
  Eigen::VectorXd r0;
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
    Dense* reduced) const {
  Report& rep = *report;
  if (extra != nullptr && !(weight > 0.0)) extra = nullptr;
  const std::set<Key> extra_keys =
      extra ? std::set<Key>(extra->keys.begin(), extra->keys.end())
            : std::set<Key>();
  std::map<Key, const Substitution*> substituted;
  for (const Substitution& s : substitutions) substituted[s.from] = &s;
  // The blocks a factor's linearisation is over: its keys with the
  // substituted ones replaced, constant blocks left out, without repeats.
  std::map<ceres::ResidualBlockId, std::vector<Key>> effective;
  for (ceres::ResidualBlockId id : blanket) {
    std::vector<Key>& keys = effective[id];
    for (const Key& key : window.Factor(id)->keys) {
      auto it = substituted.find(key);
      const Key k = it == substituted.end() ? key : it->second->to;
      if (window.IsConstant(k) || window.IsConstant(key)) continue;
      if (std::find(keys.begin(), keys.end(), k) == keys.end())
        keys.push_back(k);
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
    for (const Key& key : effective.at(id)) factors_of[key].push_back(id);
  }
  {
    // Greedy independent set, smallest blocks first.
    std::vector<Key> candidates;
    for (const Key& key : marg) {
      if (window.IsConstant(key)) continue;
      // A block of the dense extra term is coupled to all of its others.
      if (extra_keys.count(key)) {
        order_m.push_back(key);
        continue;
      }
      candidates.push_back(key);
    }
    std::stable_sort(
        candidates.begin(), candidates.end(), [&](const Key& x, const Key& y) {
          return window.Find(x)->tangent_size < window.Find(y)->tangent_size;
        });
    std::set<Key> blocked;
    for (const Key& key : candidates) {
      if (blocked.count(key)) {
        order_m.push_back(key);
        continue;
      }
      independent.insert(key);
      for (ceres::ResidualBlockId id : factors_of[key]) {
        for (const Key& other : effective.at(id)) {
          if (other != key && marg.count(other)) blocked.insert(other);
        }
      }
    }
  }
  for (ceres::ResidualBlockId id : blanket) {
    for (const Key& key : effective.at(id)) {
      if (marg.count(key) == 0 && kept.insert(key).second) {
        order_k.push_back(key);
      }
    }
  }
  for (const Key& key : extra_keys) {
    if (marg.count(key) == 0 && kept.insert(key).second) order_k.push_back(key);
  }
  std::sort(order_m.begin(), order_m.end());
  std::sort(order_k.begin(), order_k.end());
  std::map<Key, int> offset;  // into the reduced system [M \ E, K]
  int dim = 0;
  for (const Key& key : order_m) {
    offset[key] = dim;
    dim += window.Find(key)->tangent_size;
  }
  const int dim_m = dim;
  for (const Key& key : order_k) {
    offset[key] = dim;
    dim += window.Find(key)->tangent_size;
  }
  const int dim_k = dim - dim_m;
  int dim_e = 0;
  for (const Key& key : independent) dim_e += window.Find(key)->tangent_size;

  // Linearise one factor: residual and tangent Jacobians over its effective
  // blocks (a substituted block's columns mapped through A).
  const ceres::Problem& problem = window.problem();
  struct Linearized {
    Eigen::VectorXd r;
    std::vector<MatrixRM> J;  // per effective block
  };
  std::vector<MatrixRM> raw;
  auto linearize = [&](ceres::ResidualBlockId id, Linearized* lin) {
    const FactorInfo& f = *window.Factor(id);
    const std::vector<Key>& keys = effective.at(id);
    const int rows =
        problem.GetCostFunctionForResidualBlock(id)->num_residuals();
    raw.assign(f.keys.size(), MatrixRM());
    std::vector<double*> ptrs(f.keys.size(), nullptr);
    for (size_t b = 0; b < f.keys.size(); ++b) {
      if (window.IsConstant(f.keys[b])) continue;
      raw[b].resize(rows, window.Find(f.keys[b])->tangent_size);
      ptrs[b] = raw[b].data();
    }
    lin->r.resize(rows);
    double cost = 0.0;
    if (!problem.EvaluateResidualBlock(id,
                                       /*apply_loss_function=*/true,
                                       &cost,
                                       lin->r.data(),
                                       ptrs.data())) {
      return false;
    }
    auto w = weights.find(id);
    const double scale = w == weights.end() ? 1.0 : std::sqrt(w->second);
    if (scale != 1.0) lin->r *= scale;
    lin->J.assign(keys.size(), MatrixRM());
    for (size_t b = 0; b < f.keys.size(); ++b) {
      if (scale != 1.0) raw[b] *= scale;
      if (raw[b].size() == 0) continue;
      auto it = substituted.find(f.keys[b]);
      const Key k = it == substituted.end() ? f.keys[b] : it->second->to;
      const size_t e = std::find(keys.begin(), keys.end(), k) - keys.begin();
      if (e == keys.size()) continue;  // substituted onto a constant block
      MatrixRM contribution =
          it == substituted.end() ? raw[b] : MatrixRM(raw[b] * it->second->A);
      if (lin->J[e].size() == 0) {
        lin->J[e] = std::move(contribution);
      } else {
        lin->J[e] += contribution;
      }
    }
    return true;
  };

  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(dim, dim);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(dim);
  const double eps = options_.relative_eigenvalue_threshold;
  // Factors touching an independent block are handled with that block.
  std::set<ceres::ResidualBlockId> with_independent;
  for (const Key& e : independent) {
    for (ceres::ResidualBlockId id : factors_of[e]) with_independent.insert(id);
  }
  if (extra != nullptr) {
    std::vector<int> eo;  // offsets of the extra term's blocks
    for (const Key& key : extra->keys) eo.push_back(offset.at(key));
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
  Linearized lin;
  for (ceres::ResidualBlockId id : blanket) {
    if (with_independent.count(id)) continue;
    if (!linearize(id, &lin)) {
      if (error) *error = "marginalize: a blanket factor failed to evaluate";
      return false;
    }
    const std::vector<Key>& keys = effective.at(id);
    for (size_t a = 0; a < keys.size(); ++a) {
      if (lin.J[a].size() == 0) continue;
      const int oa = offset.at(keys[a]);
      g.segment(oa, lin.J[a].cols()) += lin.J[a].transpose() * lin.r;
      for (size_t b = 0; b < keys.size(); ++b) {
        if (lin.J[b].size() == 0) continue;
        H.block(oa, offset.at(keys[b]), lin.J[a].cols(), lin.J[b].cols()) +=
            lin.J[a].transpose() * lin.J[b];
      }
    }
  }
  for (const Key& e : independent) {
    const int te = window.Find(e)->tangent_size;
    Eigen::MatrixXd Hee = Eigen::MatrixXd::Zero(te, te);
    Eigen::VectorXd ge = Eigen::VectorXd::Zero(te);
    std::map<Key, Eigen::MatrixXd> Hre;  // H_{r e} for each other block r
    for (ceres::ResidualBlockId id : factors_of[e]) {
      if (!linearize(id, &lin)) {
        if (error) *error = "marginalize: a blanket factor failed to evaluate";
        return false;
      }
      const std::vector<Key>& keys = effective.at(id);
      size_t ie = 0;
      while (keys[ie] != e) ++ie;
      if (lin.J[ie].size() == 0) continue;
      Hee += lin.J[ie].transpose() * lin.J[ie];
      ge += lin.J[ie].transpose() * lin.r;
      for (size_t a = 0; a < keys.size(); ++a) {
        if (a == ie || lin.J[a].size() == 0) continue;
        const int oa = offset.at(keys[a]);
        g.segment(oa, lin.J[a].cols()) += lin.J[a].transpose() * lin.r;
        Eigen::MatrixXd& hre = Hre[keys[a]];
        if (hre.size() == 0) hre = Eigen::MatrixXd::Zero(lin.J[a].cols(), te);
        hre += lin.J[a].transpose() * lin.J[ie];
        for (size_t b = 0; b < keys.size(); ++b) {
          if (b == ie || lin.J[b].size() == 0) continue;
          H.block(oa, offset.at(keys[b]), lin.J[a].cols(), lin.J[b].cols()) +=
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

  if (reduced != nullptr) {
    reduced->keys = order_k;
    reduced->H = dim_k > 0 ? Hs : Eigen::MatrixXd(0, 0);
    reduced->g = dim_k > 0 ? gs : Eigen::VectorXd(0);
    return true;
  }
  // Factor H* = U S U^T into the prior's square root.
  prior->kept = order_k;
  prior->specs.clear();
  prior->J.resize(0, dim_k);
  prior->r0.resize(0);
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
    prior->J.resize(keep.size(), dim_k);
    prior->r0.resize(keep.size());
    for (size_t row = 0; row < keep.size(); ++row) {
      const double s = std::sqrt(l[keep[row]]);
      const Eigen::VectorXd u = es.eigenvectors().col(keep[row]);
      prior->J.row(row) = s * u.transpose();
      prior->r0[row] = u.dot(gs) / s;
    }
    for (const Key& key : order_k) {
      const BlockInfo& info = *window.Find(key);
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
  rep.prior_rank = static_cast<int>(prior->r0.size());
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
        new MarginalPriorFactor(
            std::move(prior.specs), std::move(prior.J), std::move(prior.r0)),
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
  std::set<ceres::ResidualBlockId> owned;
  std::map<ceres::ResidualBlockId, double> share;
  std::vector<std::map<ceres::ResidualBlockId, double>> weights(groups.size());
  std::vector<std::vector<ceres::ResidualBlockId>> blankets(groups.size());
  for (size_t g = 0; g < groups.size(); ++g) {
    std::set<Key> own(groups[g].keys.begin(), groups[g].keys.end());
    std::set<Key> from;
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
        if (marg.count(key) && !own.count(key) && !from.count(key)) {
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
    std::set<ceres::ResidualBlockId> touching;
    for (const Key& key : marg) {
      for (ceres::ResidualBlockId id : window->FactorsOf(key))
        touching.insert(id);
    }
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
                      groups[g].common_weight))
      return false;
  }
  if (!reps.empty()) reps.front().num_dropped_factors = dropped;
  for (const Key& key : marg) window->RemoveBlock(key);
  for (size_t g = 0; g < groups.size(); ++g) {
    if (reps[g].prior_rank == 0) continue;
    reps[g].prior =
        window->AddFactor(Module::kEstimation,
                          new MarginalPriorFactor(std::move(priors[g].specs),
                                                  std::move(priors[g].J),
                                                  std::move(priors[g].r0)),
                          nullptr,
                          priors[g].kept);
  }
  return true;
}

}  // namespace dynojepp

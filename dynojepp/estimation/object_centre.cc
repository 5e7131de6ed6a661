#include "dynojepp/estimation/object_centre.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include "Eigen/Dense"

namespace dynojepp {
namespace {

struct Fit {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  double r = 0.0;
  double cost = std::numeric_limits<double>::infinity();
  bool ok = false;
};

double Cost(const std::vector<Eigen::Vector2d>& p,
            const Eigen::Vector2d& c,
            double r) {
  double cost = 0.0;
  for (const Eigen::Vector2d& q : p) {
    const double e = (q - c).norm() - r;
    cost += e * e;
  }
  return cost;
}

// Gauss-Newton with step halving on sum (|p - c| - r)^2; r is a variable
// when `fit_radius`.
Fit GaussNewton(const std::vector<Eigen::Vector2d>& p,
                Eigen::Vector2d c,
                double r,
                bool fit_radius,
                int iterations) {
  Fit out;
  double cost = Cost(p, c, r);
  for (int it = 0; it < iterations && std::isfinite(cost); ++it) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (const Eigen::Vector2d& q : p) {
      const Eigen::Vector2d d = q - c;
      const double n = d.norm();
      if (n < 1e-12) continue;  // direction undefined: no information
      Eigen::Vector3d J;
      J << -d / n, -1.0;
      const double e = n - r;
      H += J * J.transpose();
      g += J * e;
    }
    const int dim = fit_radius ? 3 : 2;
    const Eigen::MatrixXd Hd =
        H.topLeftCorner(dim, dim) +
        1e-12 * (1.0 + H.trace()) * Eigen::MatrixXd::Identity(dim, dim);
    const Eigen::VectorXd delta = Hd.ldlt().solve(-g.head(dim));
    if (!delta.allFinite()) break;
    double step = 1.0;
    bool improved = false;
    for (int halving = 0; halving < 8; ++halving, step *= 0.5) {
      const Eigen::Vector2d c_new = c + step * delta.head<2>();
      const double r_new = fit_radius ? r + step * delta[2] : r;
      const double cost_new = Cost(p, c_new, r_new);
      if (cost_new <= cost) {
        improved = cost_new < cost;
        c = c_new;
        r = r_new;
        cost = cost_new;
        break;
      }
    }
    if (!improved) break;
  }
  out.c = c;
  out.r = r;
  out.cost = cost;
  out.ok = c.allFinite() && std::isfinite(r) && std::isfinite(cost);
  return out;
}

const Eigen::Vector2d& View(const std::vector<Eigen::Vector2d>& v, size_t i) {
  return v.size() == 1 ? v[0] : v[i];
}

}  // namespace

const char* ObjectCentreModelName(ObjectCentreModel model) {
  switch (model) {
    case ObjectCentreModel::kCircle:
      return "circle";
    case ObjectCentreModel::kFlatFace:
      return "flat_face";
    case ObjectCentreModel::kFewPoints:
      return "few_points";
  }
  return "unknown";
}

Result<ObjectCentreEstimate> EstimateObjectCentre(
    const std::vector<Eigen::Vector2d>& points,
    const std::vector<Eigen::Vector2d>& viewpoints,
    const ObjectCentreOptions& options) {
  // ---- Validation ----
  if (options.radius &&
      (!std::isfinite(*options.radius) || !(*options.radius > 0.0))) {
    return Status::Error("options.radius: must be finite and > 0");
  }
  if (!std::isfinite(options.min_radius) || !(options.min_radius > 0.0) ||
      !std::isfinite(options.max_radius) ||
      !(options.max_radius >= options.min_radius)) {
    return Status::Error(
        "options.min_radius/max_radius: need 0 < min_radius <= max_radius, "
        "finite");
  }
  if (options.iterations < 0) {
    return Status::Error("options.iterations: must be >= 0");
  }
  if (!std::isfinite(options.max_offset_factor) ||
      !(options.max_offset_factor > 0.0)) {
    return Status::Error("options.max_offset_factor: must be finite and > 0");
  }
  if (!std::isfinite(options.circle_evidence) ||
      options.circle_evidence < 0.0) {
    return Status::Error("options.circle_evidence: must be finite and >= 0");
  }
  if (points.empty()) return Status::Error("points: empty");
  if (viewpoints.size() != 1 && viewpoints.size() != points.size()) {
    std::ostringstream s;
    s << "viewpoints: " << viewpoints.size() << " given, need 1 or "
      << points.size() << " (one per point)";
    return Status::Error(s.str());
  }
  for (size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) {
      return Status::Error("points[" + std::to_string(i) + "]: not finite");
    }
  }
  for (size_t i = 0; i < viewpoints.size(); ++i) {
    if (!viewpoints[i].allFinite()) {
      return Status::Error("viewpoints[" + std::to_string(i) + "]: not finite");
    }
  }

  const size_t n = points.size();
  ObjectCentreEstimate out;
  out.num_points = static_cast<int>(n);

  // Centroid, mean viewpoint, direction away from the sensors.
  Eigen::Vector2d m = Eigen::Vector2d::Zero();
  Eigen::Vector2d v_mean = Eigen::Vector2d::Zero();
  Eigen::Vector2d away = Eigen::Vector2d::Zero();
  for (size_t i = 0; i < n; ++i) {
    m += points[i];
    v_mean += View(viewpoints, i);
    const Eigen::Vector2d d = points[i] - View(viewpoints, i);
    if (d.norm() > 1e-12) away += d.normalized();
  }
  m /= static_cast<double>(n);
  v_mean /= static_cast<double>(n);
  if (away.norm() < 1e-12) away = m - v_mean;
  away = away.norm() > 1e-12 ? Eigen::Vector2d(away.normalized())
                             : Eigen::Vector2d::UnitX();

  // The points' line: principal axes of their spread.
  Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
  for (const Eigen::Vector2d& p : points) C += (p - m) * (p - m).transpose();
  C /= static_cast<double>(n);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(C);
  const Eigen::Vector2d e_line = eig.eigenvectors().col(1);  // largest
  Eigen::Vector2d normal = eig.eigenvectors().col(0);        // smallest
  if (normal.dot(away) < 0.0) normal = -normal;
  const double s_min = std::sqrt(std::max(eig.eigenvalues()[0], 0.0));
  const double s_max = std::sqrt(std::max(eig.eigenvalues()[1], 0.0));
  out.line_rms = s_min;
  const bool spread = s_max > 1e-9;
  // A blob (coincident points, or noise larger than the extent) has no line
  // whose normal means anything: go away from the sensors.
  if (!(s_max > 3.0 * s_min)) normal = away;
  // A "face" seen edge-on (its normal more than 60 deg off the viewing
  // direction) is more likely a few points spread along the ray by depth
  // noise: its normal's sign is then a guess. Go away from the sensors.
  if (normal.dot(away) < 0.5) normal = away;

  const auto clamp_radius = [&](double r) {
    return std::clamp(r, options.min_radius, options.max_radius);
  };
  double fallback_radius = 0.0;
  if (options.radius) {
    fallback_radius = *options.radius;
  } else {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const Eigen::Vector2d& p : points) {
      lo = std::min(lo, (p - m).dot(e_line));
      hi = std::max(hi, (p - m).dot(e_line));
    }
    fallback_radius = clamp_radius(0.5 * (hi - lo));
  }
  auto finish = [&](const Eigen::Vector2d& c,
                    double r,
                    ObjectCentreModel mdl,
                    bool fitted) {
    out.centre = c;
    out.radius = r;
    out.radius_fitted = fitted;
    out.model = mdl;
    out.degenerate = mdl != ObjectCentreModel::kCircle;
    out.rms = std::sqrt(Cost(points, c, r) / static_cast<double>(n));
    return out;
  };

  if (n < 3 || !spread) {
    return finish(m + fallback_radius * away,
                  fallback_radius,
                  ObjectCentreModel::kFewPoints,
                  false);
  }

  // ---- Circle fits from several starts ----
  const auto facing = [&](const Eigen::Vector2d& c) {
    int count = 0;
    for (size_t i = 0; i < n; ++i) {
      if ((points[i] - c).dot(View(viewpoints, i) - points[i]) > 0.0) ++count;
    }
    return 2 * count >= static_cast<int>(n);
  };
  const auto mean_view_distance = [&](const Eigen::Vector2d& c) {
    double s = 0.0;
    for (size_t i = 0; i < n; ++i) s += (c - View(viewpoints, i)).norm();
    return s / static_cast<double>(n);
  };
  const auto run = [&](bool fit_radius,
                       double r0,
                       const std::vector<Eigen::Vector2d>& starts) {
    Fit best;
    double best_distance = -1.0;
    for (const Eigen::Vector2d& s : starts) {
      Fit f = GaussNewton(points, s, r0, fit_radius, options.iterations);
      if (!f.ok || !(f.r > 0.0)) continue;
      if ((f.c - m).norm() > options.max_offset_factor * f.r) continue;
      if (!facing(f.c)) continue;
      const double distance = mean_view_distance(f.c);
      const double tie = 1e-9 * (1.0 + best.cost);
      if (!best.ok || f.cost < best.cost - tie ||
          (std::abs(f.cost - best.cost) <= tie && distance > best_distance)) {
        best = f;
        best_distance = distance;
      }
    }
    return best;
  };
  const double r_start = fallback_radius;
  std::vector<Eigen::Vector2d> starts = {
      m + r_start * away, m + r_start * normal, m - r_start * normal};
  Fit best;
  if (options.radius) {
    best = run(false, *options.radius, starts);
  } else {
    // Algebraic (Kasa) circle: x^2 + y^2 + D x + E y + F = 0.
    Eigen::MatrixXd A(n, 3);
    Eigen::VectorXd b(n);
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector2d q = points[i] - m;  // centred for conditioning
      A.row(i) << q.x(), q.y(), 1.0;
      b[i] = -q.squaredNorm();
    }
    const Eigen::Vector3d def = A.colPivHouseholderQr().solve(b);
    const Eigen::Vector2d kasa = m - 0.5 * def.head<2>();
    if (kasa.allFinite()) starts.push_back(kasa);
    best = run(true, r_start, starts);
    if (best.ok &&
        (best.r < options.min_radius || best.r > options.max_radius)) {
      best = run(false, clamp_radius(best.r), starts);
    }
  }
  if (best.ok) {
    const double ssr_line = static_cast<double>(n) * s_min * s_min;
    const double variance =
        best.cost / static_cast<double>(std::max<size_t>(n, 4) - 3);
    if (ssr_line - best.cost > options.circle_evidence * variance) {
      return finish(best.c,
                    best.r,
                    ObjectCentreModel::kCircle,
                    !options.radius.has_value());
    }
  }
  return finish(m + fallback_radius * normal,
                fallback_radius,
                ObjectCentreModel::kFlatFace,
                false);
}

}  // namespace dynojepp

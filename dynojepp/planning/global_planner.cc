#include "dynojepp/planning/global_planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <sstream>
#include <stdexcept>

namespace dynojepp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string PointText(const Eigen::Vector2d& p) {
  std::ostringstream s;
  s << "(" << p.x() << ", " << p.y() << ")";
  return s.str();
}

}  // namespace

GlobalPlanner::GlobalPlanner(const Esdf* esdf,
                             const GlobalPlannerOptions& options)
    : esdf_(esdf), options_(options) {
  if (esdf_ == nullptr) throw std::invalid_argument("GlobalPlanner: no ESDF");
}

double GlobalPlanner::CellCost(int row, int col) const {
  if (row < 0 || col < 0 || row >= esdf_->map_rows() ||
      col >= esdf_->map_cols()) {
    return kInf;
  }
  const double d = esdf_->AtCell(row, col);
  if (d < options_.robot_radius) return kInf;
  if (d >= options_.inflation_radius) return 1.0;
  return 1.0 +
         options_.inflation_weight *
             std::exp(-options_.cost_scaling * (d - options_.robot_radius));
}

GlobalPlanResult GlobalPlanner::Plan(const Eigen::Vector2d& start,
                                     const Eigen::Vector2d& goal) const {
  GlobalPlanResult result;
  const int rows = esdf_->map_rows();
  const int cols = esdf_->map_cols();
  const double res = esdf_->resolution();
  auto cell_of = [&](const Eigen::Vector2d& p, int* r, int* c) {
    // Clamped to just outside the map before the cast (no int overflow).
    *c = static_cast<int>(std::clamp(
        std::floor((p.x() - esdf_->origin_x()) / res), -1.0, double(cols)));
    *r = static_cast<int>(std::clamp(
        std::floor((p.y() - esdf_->origin_y()) / res), -1.0, double(rows)));
  };
  if (!start.allFinite() || !goal.allFinite()) {
    result.message = "start or goal is not finite";
    return result;
  }
  int sr, sc, gr, gc;
  cell_of(start, &sr, &sc);
  cell_of(goal, &gr, &gc);
  auto check = [&](const char* name, const Eigen::Vector2d& p, int r, int c) {
    if (r < 0 || c < 0 || r >= rows || c >= cols) {
      result.message =
          std::string(name) + " " + PointText(p) + " is outside the map";
      return false;
    }
    if (!std::isfinite(CellCost(r, c))) {
      std::ostringstream s;
      s << name << " " << PointText(p) << " is not traversable (clearance "
        << esdf_->AtCell(r, c) << " m < robot_radius " << options_.robot_radius
        << " m)";
      result.message = s.str();
      return false;
    }
    return true;
  };
  if (!check("start", start, sr, sc) || !check("goal", goal, gr, gc)) {
    return result;
  }

  const int n = rows * cols;
  std::vector<double> g(n, kInf);
  std::vector<int> parent(n, -1);
  std::vector<char> closed(n, 0);
  auto heuristic = [&](int r, int c) {
    // Octile distance times the minimum cell cost (1): admissible.
    const double dr = std::abs(r - gr);
    const double dc = std::abs(c - gc);
    return res * (std::max(dr, dc) + (std::sqrt(2.0) - 1.0) * std::min(dr, dc));
  };
  using Entry = std::pair<double, int>;  // (f, index)
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
  const int s_idx = sr * cols + sc;
  const int g_idx = gr * cols + gc;
  g[s_idx] = 0.0;
  open.push({heuristic(sr, sc), s_idx});
  static const int kDr[8] = {1, -1, 0, 0, 1, 1, -1, -1};
  static const int kDc[8] = {0, 0, 1, -1, 1, -1, 1, -1};
  while (!open.empty()) {
    const int idx = open.top().second;
    open.pop();
    if (closed[idx]) continue;
    closed[idx] = 1;
    if (idx == g_idx) break;
    const int r = idx / cols;
    const int c = idx % cols;
    const double cost_here = CellCost(r, c);
    for (int k = 0; k < 8; ++k) {
      const int nr = r + kDr[k];
      const int nc = c + kDc[k];
      const double cost_next = CellCost(nr, nc);
      if (!std::isfinite(cost_next)) continue;
      const bool diagonal = kDr[k] != 0 && kDc[k] != 0;
      if (diagonal && (!std::isfinite(CellCost(r + kDr[k], c)) ||
                       !std::isfinite(CellCost(r, c + kDc[k])))) {
        continue;  // no corner cutting
      }
      const int n_idx = nr * cols + nc;
      if (closed[n_idx]) continue;
      const double step = diagonal ? res * std::sqrt(2.0) : res;
      const double candidate = g[idx] + step * 0.5 * (cost_here + cost_next);
      if (candidate < g[n_idx]) {
        g[n_idx] = candidate;
        parent[n_idx] = idx;
        open.push({candidate + heuristic(nr, nc), n_idx});
      }
    }
  }
  if (!std::isfinite(g[g_idx])) {
    result.message = "no path from start " + PointText(start) + " to goal " +
                     PointText(goal) +
                     ": they are not connected through traversable cells";
    return result;
  }
  std::vector<int> cells;
  for (int idx = g_idx; idx != -1; idx = parent[idx]) cells.push_back(idx);
  std::reverse(cells.begin(), cells.end());
  result.path.reserve(cells.size() + 1);
  result.path.push_back(start);
  for (size_t i = 1; i + 1 < cells.size(); ++i) {
    const int r = cells[i] / cols;
    const int c = cells[i] % cols;
    result.path.emplace_back(esdf_->origin_x() + (c + 0.5) * res,
                             esdf_->origin_y() + (r + 0.5) * res);
  }
  result.path.push_back(goal);
  result.ok = true;
  result.cost = g[g_idx];
  result.length = PathLength(result.path);
  return result;
}

double PathLength(const std::vector<Eigen::Vector2d>& path) {
  double length = 0.0;
  for (size_t i = 1; i < path.size(); ++i)
    length += (path[i] - path[i - 1]).norm();
  return length;
}

std::vector<Eigen::Vector2d> ResamplePath(
    const std::vector<Eigen::Vector2d>& path, double spacing) {
  if (!(spacing > 0.0)) {
    throw std::invalid_argument("ResamplePath: spacing must be positive");
  }
  std::vector<Eigen::Vector2d> out;
  if (path.empty()) return out;
  out.push_back(path.front());
  double next = spacing;  // arc length of the next sample
  double walked = 0.0;    // arc length at the start of segment i
  for (size_t i = 1; i < path.size(); ++i) {
    const Eigen::Vector2d a = path[i - 1];
    const Eigen::Vector2d b = path[i];
    const double len = (b - a).norm();
    while (len > 0.0 && next <= walked + len) {
      out.push_back(a + (b - a) * ((next - walked) / len));
      next += spacing;
    }
    walked += len;
  }
  if ((out.back() - path.back()).norm() > 1e-9) out.push_back(path.back());
  return out;
}

PathProjection ProjectOntoPath(const std::vector<Eigen::Vector2d>& path,
                               const Eigen::Vector2d& p,
                               double min_arc,
                               double max_arc) {
  PathProjection best;
  best.distance = kInf;
  if (path.empty()) return best;
  if (path.size() == 1) {
    best.point = path[0];
    best.distance = (p - path[0]).norm();
    return best;
  }
  double walked = 0.0;
  for (size_t i = 1; i < path.size(); ++i) {
    const Eigen::Vector2d a = path[i - 1];
    const Eigen::Vector2d ab = path[i] - a;
    const double len = ab.norm();
    const double lo = std::max(0.0, min_arc - walked);
    const double hi = std::min(len, max_arc - walked);
    if (hi >= lo) {
      double t = len > 0.0 ? (p - a).dot(ab) / len : 0.0;
      t = std::clamp(t, lo, hi);
      const Eigen::Vector2d q =
          len > 0.0 ? Eigen::Vector2d(a + ab * (t / len)) : a;
      const double d = (p - q).norm();
      if (d < best.distance) {
        best.distance = d;
        best.point = q;
        best.arc_length = walked + t;
      }
    }
    walked += len;
  }
  if (!std::isfinite(best.distance)) {
    // The window lies beyond the path: use its end.
    best.point = path.back();
    best.arc_length = walked;
    best.distance = (p - path.back()).norm();
  }
  return best;
}

Eigen::Vector3d PathPoseAt(const std::vector<Eigen::Vector2d>& path, double s) {
  if (path.empty()) throw std::invalid_argument("PathPoseAt: empty path");
  if (path.size() == 1) return Eigen::Vector3d(path[0].x(), path[0].y(), 0.0);
  double walked = 0.0;
  // Heading of the last non-degenerate segment seen (for the path's end).
  double heading = 0.0;
  for (size_t i = 1; i < path.size(); ++i) {
    const Eigen::Vector2d ab = path[i] - path[i - 1];
    const double len = ab.norm();
    if (len <= 0.0) continue;
    heading = std::atan2(ab.y(), ab.x());
    if (s <= walked + len) {
      const double t = std::max(0.0, s - walked) / len;
      const Eigen::Vector2d q = path[i - 1] + ab * t;
      return Eigen::Vector3d(q.x(), q.y(), heading);
    }
    walked += len;
  }
  return Eigen::Vector3d(path.back().x(), path.back().y(), heading);
}

LocalGoal SelectLocalGoal(const std::vector<Eigen::Vector2d>& path,
                          const Eigen::Vector2d& robot,
                          double lookahead,
                          double* progress) {
  if (path.empty()) throw std::invalid_argument("SelectLocalGoal: empty path");
  const double length = PathLength(path);
  PathProjection proj;
  if (progress != nullptr) {
    proj = ProjectOntoPath(
        path, robot, *progress - lookahead, *progress + 3.0 * lookahead);
    proj.arc_length = std::max(proj.arc_length, *progress);
    *progress = proj.arc_length;
  } else {
    proj = ProjectOntoPath(path, robot);
  }
  LocalGoal goal;
  goal.progress = proj.arc_length;
  goal.arc_length = std::min(length, proj.arc_length + lookahead);
  goal.is_final = goal.arc_length >= length - 1e-9;
  goal.pose = PathPoseAt(path, goal.arc_length);
  return goal;
}

LocalGoal VisibleLocalGoal(const std::vector<Eigen::Vector2d>& path,
                           const Eigen::Vector2d& robot,
                           const LocalGoal& carrot,
                           const Esdf& esdf,
                           double clearance,
                           double step) {
  if (path.empty() || !robot.allFinite() || !(step > 0.0)) return carrot;
  const double threshold =
      std::min(clearance, esdf.Sample(robot.x(), robot.y()));
  const double sample = esdf.resolution() / 2;
  auto in_sight = [&](const Eigen::Vector2d& q) {
    const double len = (q - robot).norm();
    const int n = static_cast<int>(std::ceil(len / sample));
    for (int i = 1; i <= n; ++i) {
      const Eigen::Vector2d p = robot + (q - robot) * (double(i) / n);
      if (esdf.Sample(p.x(), p.y()) < threshold) return false;
    }
    return true;
  };
  if (in_sight(carrot.pose.head<2>())) return carrot;
  const double length = PathLength(path);
  for (double s = carrot.arc_length - step; s >= carrot.progress - 1e-9;
       s -= step) {
    const Eigen::Vector3d pose = PathPoseAt(path, s);
    if (!in_sight(pose.head<2>())) continue;
    LocalGoal goal = carrot;
    goal.arc_length = s;
    goal.pose = pose;
    goal.is_final = s >= length - 1e-9;
    return goal;
  }
  return carrot;
}

}  // namespace dynojepp

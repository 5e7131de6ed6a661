#include "dynojepp/sim/ray_cast.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace dynojepp {
namespace sim {
namespace {

// |t_x - t_y| below which a crossing counts as passing through a corner.
constexpr double kCornerTie = 1e-12;

}  // namespace

bool SegmentBlockedByMap(const OccupancyGrid& grid,
                         const Eigen::Vector2d& a,
                         const Eigen::Vector2d& b,
                         double end_margin) {
  const Eigen::Vector2d d = b - a;
  const double length = d.norm();
  const double t_end = length > 0.0 ? 1.0 - end_margin / length : 0.0;
  // Continuous cell coordinates.
  const double ca = grid.ColOf(a.x());
  const double ra = grid.RowOf(a.y());
  const double dc = d.x() / grid.resolution;
  const double dr = d.y() / grid.resolution;
  // Saturating (a start far outside the map or NaN is an out-of-map cell).
  int col = grid.CellCol(a.x());
  int row = grid.CellRow(a.y());
  if (grid.IsOccupied(row, col)) return true;
  if (t_end <= 0.0) return false;
  const double inf = std::numeric_limits<double>::infinity();
  const int step_c = dc > 0.0 ? 1 : (dc < 0.0 ? -1 : 0);
  const int step_r = dr > 0.0 ? 1 : (dr < 0.0 ? -1 : 0);
  // Parameter t at which the segment crosses the next column / row boundary,
  // and the parameter advance per cell.
  double t_next_c = step_c > 0   ? (std::floor(ca) + 1.0 - ca) / dc
                    : step_c < 0 ? (ca - std::floor(ca)) / -dc
                                 : inf;
  double t_next_r = step_r > 0   ? (std::floor(ra) + 1.0 - ra) / dr
                    : step_r < 0 ? (ra - std::floor(ra)) / -dr
                                 : inf;
  const double dt_c = step_c != 0 ? 1.0 / std::abs(dc) : inf;
  const double dt_r = step_r != 0 ? 1.0 / std::abs(dr) : inf;
  while (true) {
    const double t = std::min(t_next_c, t_next_r);
    if (t >= t_end) return false;
    if (std::abs(t_next_c - t_next_r) <= kCornerTie) {
      col += step_c;
      row += step_r;
      t_next_c += dt_c;
      t_next_r += dt_r;
    } else if (t_next_c < t_next_r) {
      col += step_c;
      t_next_c += dt_c;
    } else {
      row += step_r;
      t_next_r += dt_r;
    }
    if (grid.IsOccupied(row, col)) return true;
  }
}

bool SegmentDiscInterval(const Eigen::Vector2d& a,
                         const Eigen::Vector2d& b,
                         const Eigen::Vector2d& centre,
                         double radius,
                         double* t_in,
                         double* t_out) {
  const Eigen::Vector2d d = b - a;
  const Eigen::Vector2d f = a - centre;
  const double qa = d.squaredNorm();
  const double qb = 2.0 * f.dot(d);
  const double qc = f.squaredNorm() - radius * radius;
  if (qa == 0.0) {
    if (qc >= 0.0) return false;
    *t_in = 0.0;
    *t_out = 1.0;
    return true;
  }
  const double disc = qb * qb - 4.0 * qa * qc;
  if (disc <= 0.0) return false;
  const double sq = std::sqrt(disc);
  const double t0 = (-qb - sq) / (2.0 * qa);
  const double t1 = (-qb + sq) / (2.0 * qa);
  if (t1 <= 0.0 || t0 >= 1.0) return false;
  *t_in = std::max(t0, 0.0);
  *t_out = std::min(t1, 1.0);
  return true;
}

bool SegmentHitsCylinder(const Eigen::Vector3d& a,
                         const Eigen::Vector3d& b,
                         const Eigen::Vector2d& centre,
                         double radius,
                         double z_min,
                         double z_max,
                         double end_margin) {
  const double length = (b - a).norm();
  if (length <= end_margin) return false;
  const Eigen::Vector3d end = a + (b - a) * (1.0 - end_margin / length);
  double t_in = 0.0;
  double t_out = 0.0;
  if (!SegmentDiscInterval(
          a.head<2>(), end.head<2>(), centre, radius, &t_in, &t_out)) {
    // A vertical segment inside the disc's footprint has no 2D extent.
    if ((a.head<2>() - end.head<2>()).squaredNorm() == 0.0 &&
        (a.head<2>() - centre).norm() < radius) {
      t_in = 0.0;
      t_out = 1.0;
    } else {
      return false;
    }
  }
  if (t_out <= t_in) return false;
  // z is linear along the segment: the part inside the disc spans
  // [z(t_in), z(t_out)]; it hits the cylinder if that overlaps [z_min, z_max].
  const double z_in = a.z() + t_in * (end.z() - a.z());
  const double z_out = a.z() + t_out * (end.z() - a.z());
  return std::max(z_in, z_out) > z_min && std::min(z_in, z_out) < z_max;
}

}  // namespace sim
}  // namespace dynojepp

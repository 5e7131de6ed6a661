// A 2D Euclidean signed distance field (ESDF) of an occupancy grid, sampled
// smoothly for the static obstacle factors (paper Sec. V-E, Eq. 10).
//
// Values at cell centres are exact (Felzenszwalb-Huttenlocher EDT, OpenCV
// distanceTransform with DIST_L2 and DIST_MASK_PRECISE):
//   esdf(cell) = resolution * (EDT_free(cell) - EDT_occupied(cell)),
// EDT_free = distance from a free cell's centre to the nearest occupied cell's
// centre (0 on occupied cells) and EDT_occupied the converse. So a free cell
// next to a wall reads +resolution, the wall cell -resolution, and the zero
// level set lies on the cell boundary between them. Near a wall the field
// therefore overestimates the distance to the wall *surface* by up to half a
// cell (it is a centre-to-centre distance): include resolution / 2 in the
// clearance d_os.
//
// Outside the map counts as occupied (DESIGN §5): the grid is padded with an
// occupied border before the EDT, so cells near the map edge see the edge as
// an obstacle and points outside read negative distances. Unknown cells are
// occupied unless EsdfOptions says otherwise.
//
// Between cell centres the field is sampled with ceres::BiCubicInterpolator
// (Catmull-Rom, C^1) over ceres::Grid2D (arguments row, col). Beyond the
// padded grid, where the interpolator would clamp to a constant, Sample()
// subtracts the distance to the padded box so that the value keeps falling
// and the gradient keeps pointing back into the map.
#ifndef DYNOJEPP_MAP_ESDF_H_
#define DYNOJEPP_MAP_ESDF_H_

#include <memory>
#include <vector>

#include "Eigen/Core"
#include "ceres/cubic_interpolation.h"
#include "ceres/jet.h"
#include "dynojepp/map/occupancy_grid.h"

namespace dynojepp {

struct EsdfOptions {
  // Unknown cells count as occupied (conservative for planning).
  bool unknown_is_occupied = true;
  // Width of the occupied border added around the map, in cells. At least 2
  // so that the bicubic stencil at the map edge reads true values.
  int padding_cells = 3;
};

class Esdf {
 public:
  explicit Esdf(const OccupancyGrid& grid, const EsdfOptions& options = {});
  Esdf(const Esdf&) = delete;
  Esdf& operator=(const Esdf&) = delete;

  // Exact signed distance (m) at the centre of cell (row, col) of the map;
  // cells within the padding (row or col in [-padding, size + padding)) are
  // allowed and are occupied.
  double AtCell(int row, int col) const;

  // Smooth signed distance (m) at world point (x, y); works for doubles and
  // Jets (derivatives from the interpolating spline).
  template <typename T>
  T Sample(const T& x, const T& y) const;

  // Value and gradient (d/dx, d/dy in 1/1) at world point (x, y).
  double Evaluate(double x, double y, Eigen::Vector2d* gradient) const;

  double resolution() const { return resolution_; }
  int map_rows() const { return rows_ - 2 * pad_; }
  int map_cols() const { return cols_ - 2 * pad_; }
  double origin_x() const { return origin_x_; }
  double origin_y() const { return origin_y_; }
  // Largest value of the field at a map cell centre (m).
  double max_distance() const { return max_distance_; }

 private:
  using Grid = ceres::Grid2D<double, 1>;
  using Interpolator = ceres::BiCubicInterpolator<Grid>;

  int rows_ = 0;  // padded
  int cols_ = 0;
  int pad_ = 0;
  double resolution_ = 0.0;
  double origin_x_ = 0.0;
  double origin_y_ = 0.0;
  double max_distance_ = 0.0;
  std::vector<double> data_;  // padded, row-major, metres
  std::unique_ptr<Grid> grid_;
  std::unique_ptr<Interpolator> interpolator_;
};

template <typename T>
T Esdf::Sample(const T& x, const T& y) const {
  using ceres::sqrt;
  using std::sqrt;
  // Continuous padded-grid coordinates; cell centres are at integers.
  const T r = (y - origin_y_) / resolution_ - 0.5 + static_cast<double>(pad_);
  const T c = (x - origin_x_) / resolution_ - 0.5 + static_cast<double>(pad_);
  // NaN in, NaN out (the interpolator would cast NaN to an int: undefined).
  if (!(r == r) || !(c == c)) return r + c;
  const double r_max = rows_ - 1;
  const double c_max = cols_ - 1;
  T excess_r(0.0);
  T excess_c(0.0);
  T rc = r;
  T cc = c;
  if (r < T(0.0)) {
    excess_r = -r;
    rc = T(0.0);
  } else if (r > T(r_max)) {
    excess_r = r - r_max;
    rc = T(r_max);
  }
  if (c < T(0.0)) {
    excess_c = -c;
    cc = T(0.0);
  } else if (c > T(c_max)) {
    excess_c = c - c_max;
    cc = T(c_max);
  }
  T f;
  interpolator_->Evaluate(rc, cc, &f);
  const bool out_r = excess_r > T(0.0);
  const bool out_c = excess_c > T(0.0);
  if (out_r && out_c) {
    f -= resolution_ * sqrt(excess_r * excess_r + excess_c * excess_c);
  } else if (out_r) {
    f -= resolution_ * excess_r;
  } else if (out_c) {
    f -= resolution_ * excess_c;
  }
  return f;
}

}  // namespace dynojepp

#endif  // DYNOJEPP_MAP_ESDF_H_

#include "dynojepp/map/esdf.h"

#include <algorithm>
#include <limits>
#include <stdexcept>

#include "opencv2/core.hpp"
#include "opencv2/imgproc.hpp"

namespace dynojepp {

Esdf::Esdf(const OccupancyGrid& grid, const EsdfOptions& options) {
  if (grid.width <= 0 || grid.height <= 0 ||
      grid.cells.size() != static_cast<size_t>(grid.width) * grid.height) {
    throw std::invalid_argument("Esdf: grid size does not match its cells");
  }
  if (!(grid.resolution > 0.0)) {
    throw std::invalid_argument("Esdf: resolution must be positive");
  }
  pad_ = std::max(2, options.padding_cells);
  rows_ = grid.height + 2 * pad_;
  cols_ = grid.width + 2 * pad_;
  resolution_ = grid.resolution;
  origin_x_ = grid.origin_x;
  origin_y_ = grid.origin_y;

  // free_mask: 255 on free cells, 0 on occupied ones (the padding included).
  cv::Mat free_mask(rows_, cols_, CV_8U, cv::Scalar(0));
  int free_count = 0;
  for (int r = 0; r < grid.height; ++r) {
    for (int c = 0; c < grid.width; ++c) {
      const CellState s = grid.At(r, c);
      const bool occupied =
          s == CellState::kOccupied ||
          (s == CellState::kUnknown && options.unknown_is_occupied);
      if (!occupied) {
        free_mask.at<std::uint8_t>(r + pad_, c + pad_) = 255;
        ++free_count;
      }
    }
  }
  cv::Mat occupied_mask = 255 - free_mask;
  cv::Mat edt_free;
  cv::Mat edt_occupied;
  // distanceTransform gives each non-zero pixel its distance to the nearest
  // zero pixel; DIST_MASK_PRECISE with DIST_L2 is the exact EDT.
  cv::distanceTransform(
      free_mask, edt_free, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
  if (free_count > 0) {
    cv::distanceTransform(occupied_mask,
                          edt_occupied,
                          cv::DIST_L2,
                          cv::DIST_MASK_PRECISE,
                          CV_32F);
  }
  // Without any free cell every distance to "free" is infinite; a bounded
  // stand-in keeps the interpolation finite.
  const double no_free_distance = static_cast<double>(rows_ + cols_);

  data_.resize(static_cast<size_t>(rows_) * cols_);
  max_distance_ = -std::numeric_limits<double>::infinity();
  for (int r = 0; r < rows_; ++r) {
    for (int c = 0; c < cols_; ++c) {
      const double d_free = edt_free.at<float>(r, c);
      const double d_occ =
          free_count > 0 ? edt_occupied.at<float>(r, c) : no_free_distance;
      const double d = resolution_ * (d_free - d_occ);
      data_[static_cast<size_t>(r) * cols_ + c] = d;
      if (r >= pad_ && r < rows_ - pad_ && c >= pad_ && c < cols_ - pad_) {
        max_distance_ = std::max(max_distance_, d);
      }
    }
  }
  grid_ = std::make_unique<Grid>(data_.data(), 0, rows_, 0, cols_);
  interpolator_ = std::make_unique<Interpolator>(*grid_);
}

double Esdf::AtCell(int row, int col) const {
  const int r = std::clamp(row + pad_, 0, rows_ - 1);
  const int c = std::clamp(col + pad_, 0, cols_ - 1);
  return data_[static_cast<size_t>(r) * cols_ + c];
}

double Esdf::Evaluate(double x, double y, Eigen::Vector2d* gradient) const {
  using Jet = ceres::Jet<double, 2>;
  const Jet d = Sample(Jet(x, 0), Jet(y, 1));
  if (gradient != nullptr) *gradient = d.v;
  return d.a;
}

}  // namespace dynojepp

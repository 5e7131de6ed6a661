#include "dynojepp/viz/matrix_pattern.h"

#include <algorithm>

#include "dynojepp/viz/canvas.h"
#include "opencv2/imgproc.hpp"

namespace dynojepp {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

cv::Size TextSize(const std::string& text, double scale, int thickness = 1) {
  int baseline = 0;
  return cv::getTextSize(text, kFont, scale, thickness, &baseline);
}

}  // namespace

MatrixPattern EmptyPattern(int rows, int cols) {
  MatrixPattern p;
  p.rows = rows;
  p.cols = cols;
  p.cells.assign(rows * cols, PatternCell());
  return p;
}

cv::Mat DrawMatrixPattern(const MatrixPattern& pattern, int cell_px) {
  const double label_scale = 0.45;
  int left = 20;
  for (const auto& l : pattern.row_group_labels) {
    left = std::max(left, TextSize(l, label_scale).width + 16);
  }
  const int title_h = pattern.title.empty() ? 10 : 40;
  const int top = title_h + 30;
  const int width = left + pattern.cols * cell_px + 20;
  const int height = top + pattern.rows * cell_px + 20;
  cv::Mat image(height, width, CV_8UC3, colors::kWhite);

  if (!pattern.title.empty()) {
    const cv::Size s = TextSize(pattern.title, 0.6, 2);
    cv::putText(
        image,
        pattern.title,
        {std::max(4, left + (pattern.cols * cell_px - s.width) / 2), 28},
        kFont,
        0.6,
        colors::kBlack,
        2,
        cv::LINE_AA);
  }
  for (int r = 0; r < pattern.rows; ++r) {
    for (int c = 0; c < pattern.cols; ++c) {
      const PatternCell& cell = pattern.at(r, c);
      const cv::Rect rect(
          left + c * cell_px, top + r * cell_px, cell_px, cell_px);
      if (cell.style == PatternCell::Style::kEmpty) continue;
      cv::rectangle(image, rect, cell.color, cv::FILLED);
      if (cell.style == PatternCell::Style::kHatched) {
        Hatch(image, rect, cell.hatch_color, 9);
      }
    }
  }
  // Cell grid, then group boundaries.
  for (int r = 0; r <= pattern.rows; ++r) {
    const int y = top + r * cell_px;
    cv::line(
        image, {left, y}, {left + pattern.cols * cell_px, y}, colors::kGrid, 1);
  }
  for (int c = 0; c <= pattern.cols; ++c) {
    const int x = left + c * cell_px;
    cv::line(
        image, {x, top}, {x, top + pattern.rows * cell_px}, colors::kGrid, 1);
  }
  int offset = 0;
  for (size_t g = 0; g <= pattern.row_group_sizes.size(); ++g) {
    const int y = top + offset * cell_px;
    cv::line(
        image, {left, y}, {left + pattern.cols * cell_px, y}, colors::kAxis, 1);
    if (g == pattern.row_group_sizes.size()) break;
    const int size = pattern.row_group_sizes[g];
    if (g < pattern.row_group_labels.size()) {
      const cv::Size s = TextSize(pattern.row_group_labels[g], label_scale);
      cv::putText(image,
                  pattern.row_group_labels[g],
                  {left - 8 - s.width, y + size * cell_px / 2 + s.height / 2},
                  kFont,
                  label_scale,
                  colors::kBlack,
                  1,
                  cv::LINE_AA);
    }
    offset += size;
  }
  offset = 0;
  for (size_t g = 0; g <= pattern.col_group_sizes.size(); ++g) {
    const int x = left + offset * cell_px;
    cv::line(
        image, {x, top}, {x, top + pattern.rows * cell_px}, colors::kAxis, 1);
    if (g == pattern.col_group_sizes.size()) break;
    const int size = pattern.col_group_sizes[g];
    if (g < pattern.col_group_labels.size()) {
      const cv::Size s = TextSize(pattern.col_group_labels[g], label_scale);
      cv::putText(image,
                  pattern.col_group_labels[g],
                  {x + size * cell_px / 2 - s.width / 2, top - 10},
                  kFont,
                  label_scale,
                  colors::kBlack,
                  1,
                  cv::LINE_AA);
    }
    offset += size;
  }
  return image;
}

}  // namespace dynojepp

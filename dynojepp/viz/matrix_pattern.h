// Pictures of sparsity patterns (the paper's Fig. 4): a grid of cells, each
// empty, solid or hatched in a colour, with labelled row and column groups
// (one group per residual block / parameter block).
#ifndef DYNOJEPP_VIZ_MATRIX_PATTERN_H_
#define DYNOJEPP_VIZ_MATRIX_PATTERN_H_

#include <string>
#include <vector>

#include "opencv2/core.hpp"

namespace dynojepp {

struct PatternCell {
  enum class Style { kEmpty, kSolid, kHatched };
  Style style = Style::kEmpty;
  cv::Scalar color;        // fill (solid) or background (hatched)
  cv::Scalar hatch_color;  // stripes of a hatched cell
};

struct MatrixPattern {
  int rows = 0;
  int cols = 0;
  std::vector<PatternCell> cells;  // row-major, rows * cols
  std::vector<std::string> row_group_labels;
  std::vector<int> row_group_sizes;  // sums to rows
  std::vector<std::string> col_group_labels;
  std::vector<int> col_group_sizes;  // sums to cols
  std::string title;

  PatternCell& at(int r, int c) { return cells[r * cols + c]; }
  const PatternCell& at(int r, int c) const { return cells[r * cols + c]; }
};

// An empty rows x cols pattern.
MatrixPattern EmptyPattern(int rows, int cols);

// Renders `pattern` with square cells of cell_px pixels.
cv::Mat DrawMatrixPattern(const MatrixPattern& pattern, int cell_px = 26);

}  // namespace dynojepp

#endif  // DYNOJEPP_VIZ_MATRIX_PATTERN_H_

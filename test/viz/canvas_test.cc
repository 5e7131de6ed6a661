#include "dynojepp/viz/canvas.h"

#include <string>

#include "dynojepp/viz/matrix_pattern.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

cv::Vec3b Pixel(const cv::Mat& image, const cv::Point2d& p) {
  return image.at<cv::Vec3b>(cvRound(p.y), cvRound(p.x));
}

bool Is(const cv::Vec3b& v, const cv::Scalar& c) {
  return v[0] == c[0] && v[1] == c[1] && v[2] == c[2];
}

Canvas::Margins Margins(int left, int right, int top, int bottom) {
  Canvas::Margins m;
  m.left = left;
  m.right = right;
  m.top = top;
  m.bottom = bottom;
  return m;
}

TEST(CanvasTest, WorldToPixelIsEqualAspectWithYUp) {
  // Plot area 400 x 200 px for a 4 m x 1 m box: scale limited by x, 100 px/m,
  // the box grows to 2 m in y around its centre.
  const Canvas canvas(
      500, 300, {0.0, 0.0}, {4.0, 1.0}, Margins(50, 50, 50, 50));
  EXPECT_DOUBLE_EQ(canvas.pixels_per_metre(), 100.0);
  EXPECT_DOUBLE_EQ(canvas.world_min().y(), -0.5);
  EXPECT_DOUBLE_EQ(canvas.world_max().y(), 1.5);
  const cv::Point2d origin = canvas.ToPixel({0.0, 0.0});
  EXPECT_DOUBLE_EQ(origin.x, 50.0);
  EXPECT_DOUBLE_EQ(origin.y, 50.0 + 150.0);
  const cv::Point2d p = canvas.ToPixel({1.0, 1.0});
  EXPECT_DOUBLE_EQ(p.x - origin.x, 100.0);
  EXPECT_DOUBLE_EQ(p.y - origin.y, -100.0);  // y up
  EXPECT_DOUBLE_EQ(canvas.MetresToPixels(0.5), 50.0);
}

TEST(CanvasTest, DiscsAreDrawnWhereTheyBelongAndClipped) {
  Canvas canvas(300, 300, {0.0, 0.0}, {2.0, 2.0}, Margins(50, 50, 50, 50));
  canvas.DrawDisc({1.0, 1.0}, 0.2, colors::kPlanning);
  EXPECT_TRUE(
      Is(Pixel(canvas.image(), canvas.ToPixel({1.0, 1.0})), colors::kPlanning));
  EXPECT_TRUE(Is(Pixel(canvas.image(), canvas.ToPixel({1.15, 1.0})),
                 colors::kPlanning));
  EXPECT_TRUE(
      Is(Pixel(canvas.image(), canvas.ToPixel({1.3, 1.0})), colors::kWhite));
  // A disc straddling the plot's left edge does not paint the margin.
  canvas.DrawDisc({0.0, 1.0}, 0.3, colors::kPlanning);
  EXPECT_TRUE(
      Is(Pixel(canvas.image(), canvas.ToPixel({0.1, 1.0})), colors::kPlanning));
  EXPECT_TRUE(
      Is(Pixel(canvas.image(), canvas.ToPixel({-0.1, 1.0})), colors::kWhite));
}

TEST(CanvasTest, CovarianceEllipseHasTheRightAxes) {
  Canvas canvas(400, 400, {-2.0, -2.0}, {2.0, 2.0}, Margins(0, 0, 0, 0));
  Eigen::Matrix2d cov;
  cov << 0.25, 0.0, 0.0, 0.04;  // sigma 0.5 m in x, 0.2 m in y
  canvas.DrawCovarianceEllipse({0.0, 0.0}, cov, 2.0, colors::kEstimation, 1);
  const cv::Mat& image = canvas.image();
  // 2 sigma: x extent 1.0 m, y extent 0.4 m.
  auto painted = [&](const Eigen::Vector2d& p) {
    const cv::Point2d q = canvas.ToPixel(p);
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (!Is(image.at<cv::Vec3b>(cvRound(q.y) + dy, cvRound(q.x) + dx),
                colors::kWhite)) {
          return true;
        }
      }
    }
    return false;
  };
  EXPECT_TRUE(painted({1.0, 0.0}));
  EXPECT_TRUE(painted({-1.0, 0.0}));
  EXPECT_TRUE(painted({0.0, 0.4}));
  EXPECT_FALSE(painted({0.0, 0.7}));
  EXPECT_FALSE(painted({0.5, 0.0}));
}

TEST(CanvasTest, CompositionAndPngErrors) {
  const cv::Mat a(10, 20, CV_8UC3, colors::kBlack);
  const cv::Mat b(30, 5, CV_8UC3, colors::kBlack);
  const cv::Mat row = SideBySide({a, b}, 3);
  EXPECT_EQ(row.cols, 28);
  EXPECT_EQ(row.rows, 30);
  const cv::Mat column = Stacked({a, b}, 2);
  EXPECT_EQ(column.cols, 20);
  EXPECT_EQ(column.rows, 42);
  std::string error;
  EXPECT_FALSE(WritePng("/nonexistent-dir/x.png", a, &error));
  EXPECT_NE(error.find("/nonexistent-dir/x.png"), std::string::npos);
}

TEST(MatrixPatternTest, CellsLandInTheirGrid) {
  MatrixPattern p = EmptyPattern(2, 3);
  p.at(1, 2).style = PatternCell::Style::kSolid;
  p.at(1, 2).color = colors::kDirected;
  p.row_group_labels = {"r1"};
  p.row_group_sizes = {2};
  p.col_group_labels = {"x"};
  p.col_group_sizes = {3};
  const cv::Mat image = DrawMatrixPattern(p, 20);
  // Count red pixels: exactly one filled cell (inside its grid lines).
  int red = 0;
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x)
      red += Is(image.at<cv::Vec3b>(y, x), colors::kDirected);
  }
  EXPECT_GT(red, 15 * 15);
  EXPECT_LE(red, 20 * 20);
}

}  // namespace
}  // namespace dynojepp

// A 2D plot canvas over OpenCV: a world box in metres mapped with equal
// aspect into a plot area (x right, y up), axes with ticks and labels in
// metres, a title, and drawing of polylines, discs, circles, covariance
// ellipses, markers, text and legends. Drawing in world coordinates is
// clipped to the plot area. Used for the toy example's figures and for
// pictures of simulator runs.
#ifndef DYNOJEPP_VIZ_CANVAS_H_
#define DYNOJEPP_VIZ_CANVAS_H_

#include <string>
#include <vector>

#include "Eigen/Core"
#include "opencv2/core.hpp"

namespace dynojepp {

// Colours (OpenCV BGR). The module colours follow the paper's figures.
namespace colors {
const cv::Scalar kWhite(255, 255, 255);
const cv::Scalar kBlack(0, 0, 0);
const cv::Scalar kGrid(228, 228, 228);
const cv::Scalar kAxis(90, 90, 90);
const cv::Scalar kEstimation(60, 160, 40);   // green
const cv::Scalar kPlanning(0, 140, 255);     // orange
const cv::Scalar kPrediction(200, 120, 30);  // blue
const cv::Scalar kDirected(40, 40, 220);     // red
const cv::Scalar kObstacle(120, 120, 120);   // grey
const cv::Scalar kGhost(185, 185, 185);      // light grey, for references
}  // namespace colors

enum class MarkerShape { kCircle, kSquare, kDiamond, kTriangle, kCross, kStar };

struct LegendEntry {
  enum class Kind {
    kLine,
    kDashedLine,
    kMarker,
    kPatch,
    kHatchedPatch,
    kEllipse
  };
  std::string label;
  cv::Scalar color;
  Kind kind = Kind::kLine;
  MarkerShape marker = MarkerShape::kCircle;
  cv::Scalar hatch_color = cv::Scalar(0, 0, 0);  // stripes of kHatchedPatch
};

class Canvas {
 public:
  struct Margins {
    int left = 70;
    int right = 20;
    int top = 50;
    int bottom = 60;
  };

  // A width x height image whose plot area shows at least the world box
  // [min, max] (metres); the box is grown along one axis to keep the aspect
  // ratio 1.
  Canvas(int width,
         int height,
         const Eigen::Vector2d& world_min,
         const Eigen::Vector2d& world_max,
         const Margins& margins);
  Canvas(int width,
         int height,
         const Eigen::Vector2d& world_min,
         const Eigen::Vector2d& world_max)
      : Canvas(width, height, world_min, world_max, Margins()) {}

  // World -> pixel, in full-image coordinates.
  cv::Point2d ToPixel(const Eigen::Vector2d& p) const;
  double MetresToPixels(double metres) const { return metres * scale_; }
  double pixels_per_metre() const { return scale_; }
  const Eigen::Vector2d& world_min() const { return world_min_; }
  const Eigen::Vector2d& world_max() const { return world_max_; }

  // Grid lines and ticks every tick_step metres, labelled, with axis names.
  void DrawAxes(double tick_step,
                const std::string& x_label = "x [m]",
                const std::string& y_label = "y [m]");
  // Centred above the plot area; an optional smaller second line.
  void DrawTitle(const std::string& title, const std::string& subtitle = "");

  void DrawPolyline(const std::vector<Eigen::Vector2d>& points,
                    const cv::Scalar& color,
                    int thickness = 2,
                    bool dashed = false);
  void DrawDisc(const Eigen::Vector2d& center,
                double radius,
                const cv::Scalar& fill,
                double alpha = 1.0);
  void DrawCircle(const Eigen::Vector2d& center,
                  double radius,
                  const cv::Scalar& color,
                  int thickness = 1,
                  bool dashed = false);
  // The ellipse {x : (x - mean)^T cov^{-1} (x - mean) = scale^2}; e.g. scale
  // 2.4477 for 95 % in 2D. Optional translucent fill.
  void DrawCovarianceEllipse(const Eigen::Vector2d& mean,
                             const Eigen::Matrix2d& cov,
                             double scale,
                             const cv::Scalar& color,
                             int thickness = 2,
                             double fill_alpha = 0.0,
                             bool dashed = false);
  void DrawMarker(const Eigen::Vector2d& p,
                  MarkerShape shape,
                  const cv::Scalar& color,
                  int size_px = 9,
                  bool filled = true);
  // Text anchored at a world point, shifted by offset_px (x right, y down).
  void DrawText(const Eigen::Vector2d& p,
                const std::string& text,
                const cv::Scalar& color,
                const cv::Point& offset_px = cv::Point(6, -6),
                double font_scale = 0.5);
  // A boxed legend inside the plot area at the top-left (or top-right)
  // corner.
  void DrawLegend(const std::vector<LegendEntry>& entries,
                  bool top_right = false);

  const cv::Mat& image() const { return image_; }

 private:
  cv::Point ToPixelInt(const Eigen::Vector2d& p) const;
  void DashedLine(cv::Mat& target,
                  cv::Point2d a,
                  cv::Point2d b,
                  const cv::Scalar& color,
                  int thickness);

  cv::Mat image_;
  cv::Mat plot_;  // ROI of image_: the plot area, for clipping
  cv::Rect plot_rect_;
  Eigen::Vector2d world_min_;
  Eigen::Vector2d world_max_;
  double scale_ = 1.0;  // pixels per metre
};

// Draws a legend row (no box) across a strip image of the given width.
cv::Mat LegendStrip(int width, const std::vector<LegendEntry>& entries);

// Places images side by side (top-aligned, white padding) or one above the
// other (left-aligned).
cv::Mat SideBySide(const std::vector<cv::Mat>& images, int gap = 0);
cv::Mat Stacked(const std::vector<cv::Mat>& images, int gap = 0);

// A white strip with centred title text (shrunk to fit the width).
cv::Mat TitleStrip(int width,
                   const std::string& title,
                   double font_scale = 0.8,
                   int thickness = 2);

// Draws stripes ("/") of `color` over `rect` of `image`.
void Hatch(cv::Mat& image,
           const cv::Rect& rect,
           const cv::Scalar& color,
           int spacing = 8);

// Writes a PNG; false with a message in *error on failure.
bool WritePng(const std::string& path,
              const cv::Mat& image,
              std::string* error);

}  // namespace dynojepp

#endif  // DYNOJEPP_VIZ_CANVAS_H_

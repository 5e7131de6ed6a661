#include "dynojepp/viz/canvas.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "Eigen/Eigenvalues"
#include "opencv2/imgcodecs.hpp"
#include "opencv2/imgproc.hpp"

namespace dynojepp {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

std::string TickLabel(double v, double step) {
  char buffer[32];
  const int decimals = step >= 1.0 ? 0 : (step >= 0.1 ? 1 : 2);
  std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, v == 0.0 ? 0.0 : v);
  return buffer;
}

void PutText(cv::Mat& image,
             const std::string& text,
             cv::Point origin,
             double scale,
             const cv::Scalar& color,
             int thickness = 1) {
  cv::putText(image, text, origin, kFont, scale, color, thickness, cv::LINE_AA);
}

cv::Size TextSize(const std::string& text, double scale, int thickness = 1) {
  int baseline = 0;
  return cv::getTextSize(text, kFont, scale, thickness, &baseline);
}

// Marker polygon vertices around c.
std::vector<cv::Point> MarkerPolygon(cv::Point2d c,
                                     MarkerShape shape,
                                     double r) {
  std::vector<cv::Point> pts;
  auto add = [&](double dx, double dy) {
    pts.emplace_back(cvRound(c.x + dx), cvRound(c.y + dy));
  };
  switch (shape) {
    case MarkerShape::kSquare:
      add(-r, -r), add(r, -r), add(r, r), add(-r, r);
      break;
    case MarkerShape::kDiamond:
      add(0, -1.3 * r), add(1.3 * r, 0), add(0, 1.3 * r), add(-1.3 * r, 0);
      break;
    case MarkerShape::kTriangle:
      add(0, -1.3 * r), add(1.2 * r, 0.8 * r), add(-1.2 * r, 0.8 * r);
      break;
    case MarkerShape::kStar:
      for (int i = 0; i < 10; ++i) {
        const double a = -M_PI / 2 + i * M_PI / 5;
        const double rr = (i % 2 == 0) ? 1.5 * r : 0.65 * r;
        add(rr * std::cos(a), rr * std::sin(a));
      }
      break;
    default:
      break;
  }
  return pts;
}

void DrawMarkerAt(cv::Mat& image,
                  cv::Point2d c,
                  MarkerShape shape,
                  const cv::Scalar& color,
                  int size_px,
                  bool filled) {
  const double r = size_px / 2.0;
  if (shape == MarkerShape::kCircle) {
    cv::circle(image,
               cv::Point(cvRound(c.x), cvRound(c.y)),
               cvRound(r),
               color,
               filled ? cv::FILLED : 2,
               cv::LINE_AA);
    if (filled) {
      cv::circle(image,
                 cv::Point(cvRound(c.x), cvRound(c.y)),
                 cvRound(r),
                 colors::kBlack,
                 1,
                 cv::LINE_AA);
    }
    return;
  }
  if (shape == MarkerShape::kCross) {
    cv::line(image,
             cv::Point(cvRound(c.x - r), cvRound(c.y - r)),
             cv::Point(cvRound(c.x + r), cvRound(c.y + r)),
             color,
             2,
             cv::LINE_AA);
    cv::line(image,
             cv::Point(cvRound(c.x - r), cvRound(c.y + r)),
             cv::Point(cvRound(c.x + r), cvRound(c.y - r)),
             color,
             2,
             cv::LINE_AA);
    return;
  }
  const std::vector<cv::Point> pts = MarkerPolygon(c, shape, r);
  if (filled) {
    cv::fillPoly(
        image, std::vector<std::vector<cv::Point>>{pts}, color, cv::LINE_AA);
    cv::polylines(image, pts, true, colors::kBlack, 1, cv::LINE_AA);
  } else {
    cv::polylines(image, pts, true, color, 2, cv::LINE_AA);
  }
}

// One legend symbol in a 28 x 14 box whose left-centre is `at`.
void DrawLegendSymbol(cv::Mat& image, cv::Point at, const LegendEntry& e) {
  const cv::Point a(at.x, at.y);
  const cv::Point b(at.x + 28, at.y);
  switch (e.kind) {
    case LegendEntry::Kind::kLine:
      cv::line(image, a, b, e.color, 2, cv::LINE_AA);
      break;
    case LegendEntry::Kind::kDashedLine:
      for (int x = 0; x < 28; x += 10) {
        cv::line(image,
                 cv::Point(at.x + x, at.y),
                 cv::Point(at.x + std::min(x + 6, 28), at.y),
                 e.color,
                 2,
                 cv::LINE_AA);
      }
      break;
    case LegendEntry::Kind::kMarker:
      DrawMarkerAt(
          image, cv::Point2d(at.x + 14, at.y), e.marker, e.color, 10, true);
      break;
    case LegendEntry::Kind::kPatch:
      cv::rectangle(image,
                    cv::Point(at.x + 4, at.y - 7),
                    cv::Point(at.x + 24, at.y + 7),
                    e.color,
                    cv::FILLED);
      break;
    case LegendEntry::Kind::kHatchedPatch: {
      const cv::Rect rect(at.x + 4, at.y - 7, 20, 15);
      cv::rectangle(image, rect, e.color, cv::FILLED);
      Hatch(image, rect, e.hatch_color, 6);
      break;
    }
    case LegendEntry::Kind::kEllipse:
      cv::ellipse(image,
                  cv::Point(at.x + 14, at.y),
                  cv::Size(12, 6),
                  0,
                  0,
                  360,
                  e.color,
                  2,
                  cv::LINE_AA);
      break;
  }
}

}  // namespace

Canvas::Canvas(int width,
               int height,
               const Eigen::Vector2d& world_min,
               const Eigen::Vector2d& world_max,
               const Margins& margins)
    : image_(height, width, CV_8UC3, colors::kWhite) {
  plot_rect_ = cv::Rect(margins.left,
                        margins.top,
                        std::max(1, width - margins.left - margins.right),
                        std::max(1, height - margins.top - margins.bottom));
  plot_ = image_(plot_rect_);
  const Eigen::Vector2d size = (world_max - world_min).cwiseMax(1e-9);
  scale_ = std::min(plot_rect_.width / size.x(), plot_rect_.height / size.y());
  // Grow the box to fill the plot area at this scale, centred.
  const Eigen::Vector2d centre = 0.5 * (world_min + world_max);
  const Eigen::Vector2d half(0.5 * plot_rect_.width / scale_,
                             0.5 * plot_rect_.height / scale_);
  world_min_ = centre - half;
  world_max_ = centre + half;
}

cv::Point2d Canvas::ToPixel(const Eigen::Vector2d& p) const {
  return cv::Point2d(plot_rect_.x + (p.x() - world_min_.x()) * scale_,
                     plot_rect_.y + (world_max_.y() - p.y()) * scale_);
}

cv::Point Canvas::ToPixelInt(const Eigen::Vector2d& p) const {
  const cv::Point2d q = ToPixel(p);
  return cv::Point(cvRound(q.x - plot_rect_.x), cvRound(q.y - plot_rect_.y));
}

void Canvas::DrawAxes(double tick_step,
                      const std::string& x_label,
                      const std::string& y_label) {
  const double first_x = std::ceil(world_min_.x() / tick_step) * tick_step;
  const double first_y = std::ceil(world_min_.y() / tick_step) * tick_step;
  const int bottom = plot_rect_.y + plot_rect_.height;
  const int left = plot_rect_.x;
  for (double x = first_x; x <= world_max_.x() + 1e-9; x += tick_step) {
    const int px = cvRound(ToPixel({x, 0.0}).x);
    cv::line(image_, {px, plot_rect_.y}, {px, bottom}, colors::kGrid, 1);
    cv::line(image_, {px, bottom}, {px, bottom + 5}, colors::kAxis, 1);
    const std::string label = TickLabel(x, tick_step);
    const cv::Size s = TextSize(label, 0.45);
    PutText(image_,
            label,
            {px - s.width / 2, bottom + 8 + s.height},
            0.45,
            colors::kAxis);
  }
  for (double y = first_y; y <= world_max_.y() + 1e-9; y += tick_step) {
    const int py = cvRound(ToPixel({0.0, y}).y);
    cv::line(
        image_, {left, py}, {left + plot_rect_.width, py}, colors::kGrid, 1);
    cv::line(image_, {left - 5, py}, {left, py}, colors::kAxis, 1);
    const std::string label = TickLabel(y, tick_step);
    const cv::Size s = TextSize(label, 0.45);
    PutText(image_,
            label,
            {left - 8 - s.width, py + s.height / 2},
            0.45,
            colors::kAxis);
  }
  cv::rectangle(image_, plot_rect_, colors::kAxis, 1);
  const cv::Size xs = TextSize(x_label, 0.5);
  PutText(image_,
          x_label,
          {plot_rect_.x + plot_rect_.width / 2 - xs.width / 2, bottom + 44},
          0.5,
          colors::kBlack);
  // The y label, rotated: draw into a strip and rotate it.
  const cv::Size ys = TextSize(y_label, 0.5);
  cv::Mat strip(ys.height + 8, ys.width + 4, CV_8UC3, colors::kWhite);
  PutText(strip, y_label, {2, ys.height + 2}, 0.5, colors::kBlack);
  cv::Mat rotated;
  cv::rotate(strip, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  const int x0 = std::max(0, left - 62);
  const int y0 =
      std::max(0, plot_rect_.y + plot_rect_.height / 2 - rotated.rows / 2);
  if (x0 + rotated.cols <= image_.cols && y0 + rotated.rows <= image_.rows) {
    rotated.copyTo(image_(cv::Rect(x0, y0, rotated.cols, rotated.rows)));
  }
}

void Canvas::DrawTitle(const std::string& title, const std::string& subtitle) {
  const double scale = 0.6;
  const cv::Size s = TextSize(title, scale, 2);
  const int cx = plot_rect_.x + plot_rect_.width / 2;
  const int y = subtitle.empty() ? plot_rect_.y - 14 : plot_rect_.y - 28;
  PutText(image_, title, {cx - s.width / 2, y}, scale, colors::kBlack, 2);
  if (!subtitle.empty()) {
    const cv::Size t = TextSize(subtitle, 0.45);
    PutText(image_,
            subtitle,
            {cx - t.width / 2, plot_rect_.y - 9},
            0.45,
            colors::kAxis);
  }
}

void Canvas::DashedLine(cv::Mat& target,
                        cv::Point2d a,
                        cv::Point2d b,
                        const cv::Scalar& color,
                        int thickness) {
  const double length = std::hypot(b.x - a.x, b.y - a.y);
  const double dash = 9.0, gap = 6.0;
  for (double s = 0.0; s < length; s += dash + gap) {
    const double e = std::min(s + dash, length);
    const cv::Point2d p = a + (b - a) * (s / length);
    const cv::Point2d q = a + (b - a) * (e / length);
    cv::line(target,
             cv::Point(cvRound(p.x), cvRound(p.y)),
             cv::Point(cvRound(q.x), cvRound(q.y)),
             color,
             thickness,
             cv::LINE_AA);
  }
}

void Canvas::DrawPolyline(const std::vector<Eigen::Vector2d>& points,
                          const cv::Scalar& color,
                          int thickness,
                          bool dashed) {
  for (size_t i = 1; i < points.size(); ++i) {
    const cv::Point a = ToPixelInt(points[i - 1]);
    const cv::Point b = ToPixelInt(points[i]);
    if (dashed) {
      DashedLine(plot_, a, b, color, thickness);
    } else {
      cv::line(plot_, a, b, color, thickness, cv::LINE_AA);
    }
  }
}

void Canvas::DrawDisc(const Eigen::Vector2d& center,
                      double radius,
                      const cv::Scalar& fill,
                      double alpha) {
  const int r = std::max(1, cvRound(radius * scale_));
  if (alpha >= 1.0) {
    cv::circle(plot_, ToPixelInt(center), r, fill, cv::FILLED, cv::LINE_AA);
    return;
  }
  cv::Mat overlay = plot_.clone();
  cv::circle(overlay, ToPixelInt(center), r, fill, cv::FILLED, cv::LINE_AA);
  cv::addWeighted(overlay, alpha, plot_, 1.0 - alpha, 0.0, plot_);
}

void Canvas::DrawCircle(const Eigen::Vector2d& center,
                        double radius,
                        const cv::Scalar& color,
                        int thickness,
                        bool dashed) {
  if (!dashed) {
    cv::circle(plot_,
               ToPixelInt(center),
               std::max(1, cvRound(radius * scale_)),
               color,
               thickness,
               cv::LINE_AA);
    return;
  }
  const int n = 48;
  for (int i = 0; i < n; i += 2) {
    const double a0 = 2 * M_PI * i / n, a1 = 2 * M_PI * (i + 1) / n;
    DrawPolyline(
        {center + radius * Eigen::Vector2d(std::cos(a0), std::sin(a0)),
         center + radius * Eigen::Vector2d(std::cos(a1), std::sin(a1))},
        color,
        thickness);
  }
}

void Canvas::DrawCovarianceEllipse(const Eigen::Vector2d& mean,
                                   const Eigen::Matrix2d& cov,
                                   double scale,
                                   const cv::Scalar& color,
                                   int thickness,
                                   double fill_alpha,
                                   bool dashed) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(0.5 *
                                                     (cov + cov.transpose()));
  const Eigen::Vector2d radii =
      scale * eig.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  const Eigen::Matrix2d axes = eig.eigenvectors();
  std::vector<Eigen::Vector2d> pts;
  const int n = 72;
  for (int i = 0; i <= n; ++i) {
    const double a = 2 * M_PI * i / n;
    pts.push_back(mean + axes * Eigen::Vector2d(radii.x() * std::cos(a),
                                                radii.y() * std::sin(a)));
  }
  if (fill_alpha > 0.0) {
    std::vector<cv::Point> poly;
    for (const auto& p : pts) poly.push_back(ToPixelInt(p));
    cv::Mat overlay = plot_.clone();
    cv::fillPoly(
        overlay, std::vector<std::vector<cv::Point>>{poly}, color, cv::LINE_AA);
    cv::addWeighted(overlay, fill_alpha, plot_, 1.0 - fill_alpha, 0.0, plot_);
  }
  if (dashed) {
    for (int i = 0; i + 1 < n; i += 2)
      DrawPolyline({pts[i], pts[i + 1]}, color, thickness);
  } else {
    DrawPolyline(pts, color, thickness);
  }
}

void Canvas::DrawMarker(const Eigen::Vector2d& p,
                        MarkerShape shape,
                        const cv::Scalar& color,
                        int size_px,
                        bool filled) {
  const cv::Point q = ToPixelInt(p);
  DrawMarkerAt(plot_, cv::Point2d(q.x, q.y), shape, color, size_px, filled);
}

void Canvas::DrawText(const Eigen::Vector2d& p,
                      const std::string& text,
                      const cv::Scalar& color,
                      const cv::Point& offset_px,
                      double font_scale) {
  PutText(plot_, text, ToPixelInt(p) + offset_px, font_scale, color);
}

void Canvas::DrawLegend(const std::vector<LegendEntry>& entries,
                        bool top_right) {
  const double scale = 0.45;
  int width = 0;
  for (const auto& e : entries)
    width = std::max(width, TextSize(e.label, scale).width);
  const int row = 20;
  const cv::Size box(width + 52, row * static_cast<int>(entries.size()) + 10);
  const cv::Point origin(top_right ? plot_.cols - box.width - 8 : 8, 8);
  cv::Mat overlay = plot_.clone();
  cv::rectangle(overlay, cv::Rect(origin, box), colors::kWhite, cv::FILLED);
  cv::addWeighted(overlay, 0.85, plot_, 0.15, 0.0, plot_);
  cv::rectangle(plot_, cv::Rect(origin, box), colors::kAxis, 1);
  for (size_t i = 0; i < entries.size(); ++i) {
    const int y = origin.y + 15 + row * static_cast<int>(i);
    DrawLegendSymbol(plot_, {origin.x + 8, y}, entries[i]);
    PutText(
        plot_, entries[i].label, {origin.x + 44, y + 5}, scale, colors::kBlack);
  }
}

cv::Mat LegendStrip(int width, const std::vector<LegendEntry>& entries) {
  const double scale = 0.5;
  // Lay entries out in rows that fit the width.
  std::vector<std::vector<int>> rows(1);
  int x = 20;
  for (size_t i = 0; i < entries.size(); ++i) {
    const int w = 44 + TextSize(entries[i].label, scale).width + 28;
    if (x + w > width - 20 && !rows.back().empty()) {
      rows.emplace_back();
      x = 20;
    }
    rows.back().push_back(static_cast<int>(i));
    x += w;
  }
  cv::Mat strip(
      28 * static_cast<int>(rows.size()) + 12, width, CV_8UC3, colors::kWhite);
  for (size_t r = 0; r < rows.size(); ++r) {
    int total = 0;
    for (int i : rows[r])
      total += 44 + TextSize(entries[i].label, scale).width + 28;
    int cx = std::max(20, (width - total) / 2);
    const int y = 20 + 28 * static_cast<int>(r);
    for (int i : rows[r]) {
      DrawLegendSymbol(strip, {cx, y}, entries[i]);
      PutText(strip, entries[i].label, {cx + 36, y + 6}, scale, colors::kBlack);
      cx += 44 + TextSize(entries[i].label, scale).width + 28;
    }
  }
  return strip;
}

cv::Mat SideBySide(const std::vector<cv::Mat>& images, int gap) {
  int width = 0, height = 0;
  for (const auto& m : images) {
    width += m.cols;
    height = std::max(height, m.rows);
  }
  width += gap * std::max(0, static_cast<int>(images.size()) - 1);
  cv::Mat out(height, width, CV_8UC3, colors::kWhite);
  int x = 0;
  for (const auto& m : images) {
    m.copyTo(out(cv::Rect(x, 0, m.cols, m.rows)));
    x += m.cols + gap;
  }
  return out;
}

cv::Mat Stacked(const std::vector<cv::Mat>& images, int gap) {
  int width = 0, height = 0;
  for (const auto& m : images) {
    height += m.rows;
    width = std::max(width, m.cols);
  }
  height += gap * std::max(0, static_cast<int>(images.size()) - 1);
  cv::Mat out(height, width, CV_8UC3, colors::kWhite);
  int y = 0;
  for (const auto& m : images) {
    m.copyTo(out(cv::Rect(0, y, m.cols, m.rows)));
    y += m.rows + gap;
  }
  return out;
}

void Hatch(cv::Mat& image,
           const cv::Rect& rect,
           const cv::Scalar& color,
           int spacing) {
  cv::Mat roi = image(rect & cv::Rect(0, 0, image.cols, image.rows));
  const int n = roi.rows + roi.cols;
  for (int k = -roi.rows; k < n; k += spacing) {
    cv::line(roi, {k, roi.rows}, {k + roi.rows, 0}, color, 2, cv::LINE_AA);
  }
}

cv::Mat TitleStrip(int width,
                   const std::string& title,
                   double font_scale,
                   int thickness) {
  while (font_scale > 0.3 &&
         TextSize(title, font_scale, thickness).width > width - 20) {
    font_scale -= 0.05;
  }
  const cv::Size s = TextSize(title, font_scale, thickness);
  cv::Mat strip(s.height + 24, width, CV_8UC3, colors::kWhite);
  PutText(strip,
          title,
          {(width - s.width) / 2, s.height + 12},
          font_scale,
          colors::kBlack,
          thickness);
  return strip;
}

bool WritePng(const std::string& path,
              const cv::Mat& image,
              std::string* error) {
  bool ok = false;
  try {
    ok = cv::imwrite(path, image);
  } catch (const cv::Exception& e) {
    if (error != nullptr) *error = "cannot write " + path + ": " + e.what();
    return false;
  }
  if (!ok && error != nullptr) *error = "cannot write " + path;
  return ok;
}

}  // namespace dynojepp

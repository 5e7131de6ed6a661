#include "dynojepp/toy/toy_figures.h"

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "dynojepp/viz/canvas.h"

namespace dynojepp {
namespace {

constexpr double kNonZero = 1e-12;

Eigen::Vector2d V2(const std::vector<double>& v) { return {v[0], v[1]}; }

std::string Format(const char* format, double x) {
  char buffer[128];
  std::snprintf(buffer, sizeof(buffer), format, x);
  return buffer;
}

const char* kBlockLabels[kNumToyBlocks] = {
    "m0", "X_k-1", "X_k", "X_k+1", "X_k+2"};

std::vector<LegendEntry> TrajectoryLegend() {
  using K = LegendEntry::Kind;
  return {
      {"estimated poses X_k-1, X_k", colors::kEstimation, K::kLine},
      {"estimated point m0",
       colors::kEstimation,
       K::kMarker,
       MarkerShape::kStar},
      {"95% marginal covariance", colors::kEstimation, K::kEllipse},
      {"planned poses X_k+1, X_k+2", colors::kPlanning, K::kDashedLine},
      {"obstacle", colors::kObstacle, K::kPatch},
      {"safety margin", colors::kObstacle, K::kDashedLine},
      {"estimate of case (a)", colors::kGhost, K::kEllipse},
  };
}

cv::Mat DrawPanel(const ToyExampleResults& results, const ToyCaseResult& r) {
  const ToyExampleConfig& c = results.config;
  Canvas canvas(560, 500, {-0.55, -1.05}, {3.55, 1.75});
  canvas.DrawAxes(0.5);
  // Obstacle and its safety margin.
  canvas.DrawDisc(
      c.obstacle_center, c.obstacle_radius, colors::kObstacle, 0.55);
  canvas.DrawCircle(c.obstacle_center, c.obstacle_radius, colors::kObstacle, 2);
  canvas.DrawCircle(c.obstacle_center,
                    c.obstacle_radius + c.safety_margin,
                    colors::kObstacle,
                    1,
                    /*dashed=*/true);

  const ToyCaseResult& a = results[ToyCase::kA];
  const bool ghost = &r != &a;
  if (ghost) {
    for (int b = 0; b < kNumEstimatedToyBlocks; ++b) {
      canvas.DrawCovarianceEllipse(V2(a.values[b]),
                                   a.covariances[b],
                                   kEllipse95,
                                   colors::kGhost,
                                   2,
                                   0.0,
                                   true);
    }
    canvas.DrawPolyline(
        {V2(a.values[kXkm1]), V2(a.values[kXk])}, colors::kGhost, 2);
  }

  // Estimation: poses, the point, ellipses, the measurement rays.
  const Eigen::Vector2d m0 = V2(r.values[kM0]);
  const Eigen::Vector2d xkm1 = V2(r.values[kXkm1]);
  const Eigen::Vector2d xk = V2(r.values[kXk]);
  const cv::Scalar ray(190, 220, 180);
  canvas.DrawPolyline({xkm1, m0}, ray, 1, true);
  canvas.DrawPolyline({xk, m0}, ray, 1, true);
  for (int b = 0; b < kNumEstimatedToyBlocks; ++b) {
    canvas.DrawCovarianceEllipse(V2(r.values[b]),
                                 r.covariances[b],
                                 kEllipse95,
                                 colors::kEstimation,
                                 2,
                                 0.12);
  }
  canvas.DrawPolyline({xkm1, xk}, colors::kEstimation, 3);

  // Planning.
  const Eigen::Vector2d xkp1 = V2(r.values[kXkp1]);
  const Eigen::Vector2d xkp2 = V2(r.values[kXkp2]);
  canvas.DrawPolyline({xk, xkp1, xkp2}, colors::kPlanning, 3, true);
  canvas.DrawMarker(xkp1, MarkerShape::kCircle, colors::kPlanning, 11);
  canvas.DrawMarker(xkp2, MarkerShape::kCircle, colors::kPlanning, 11);
  canvas.DrawMarker(xkm1, MarkerShape::kCircle, colors::kEstimation, 11);
  canvas.DrawMarker(xk, MarkerShape::kCircle, colors::kEstimation, 11);
  canvas.DrawMarker(m0, MarkerShape::kStar, colors::kEstimation, 12);

  canvas.DrawText(xkm1, "X_k-1", colors::kBlack, {-20, 26});
  canvas.DrawText(xk, "X_k", colors::kBlack, {-10, 26});
  canvas.DrawText(xkp1, "X_k+1", colors::kBlack, {-22, 26});
  canvas.DrawText(xkp2, "X_k+2", colors::kBlack, {-22, 26});
  canvas.DrawText(m0, "m0", colors::kBlack, {12, -8});

  std::string subtitle;
  const double shift = (xk - V2(a.values[kXk])).norm();
  const std::string clearance =
      r.clearance < 0.0
          ? Format("plan enters the obstacle by %.2f m", -r.clearance)
          : Format("plan clears it by %.2f m", r.clearance);
  if (!ghost) {
    subtitle = clearance;
  } else if (shift > 1e-6) {
    subtitle = Format("X_k moved %.2f m from (a); ", shift) + clearance;
  } else {
    subtitle = Format("estimate = (a) to %.0e m; ", shift) + clearance;
  }
  canvas.DrawTitle(r.title, subtitle);
  return canvas.image().clone();
}

bool NonZero(double v) { return std::abs(v) > kNonZero; }

const cv::Scalar& ModuleColor(Module m) {
  return m == Module::kEstimation ? colors::kEstimation : colors::kPlanning;
}

Module BlockModule(int column) {
  return column / 2 < kNumEstimatedToyBlocks ? Module::kEstimation
                                             : Module::kPlanning;
}

void GroupLabels(MatrixPattern* p,
                 const std::vector<int>& row_factor,
                 const ToyGraph& g) {
  for (int b = 0; b < kNumToyBlocks; ++b) {
    p->col_group_labels.push_back(kBlockLabels[b]);
    p->col_group_sizes.push_back(2);
  }
  for (size_t i = 0; i < row_factor.size();) {
    size_t j = i;
    while (j < row_factor.size() && row_factor[j] == row_factor[i]) ++j;
    p->row_group_labels.push_back(g.factors()[row_factor[i]].name.substr(0, 2));
    p->row_group_sizes.push_back(static_cast<int>(j - i));
    i = j;
  }
}

void BlockLabels(MatrixPattern* p) {
  for (int b = 0; b < kNumToyBlocks; ++b) {
    p->col_group_labels.push_back(kBlockLabels[b]);
    p->col_group_sizes.push_back(2);
    p->row_group_labels.push_back(kBlockLabels[b]);
    p->row_group_sizes.push_back(2);
  }
}

}  // namespace

MatrixPattern DirectedJacobianPattern(const ToyExampleResults& results) {
  const ToyCaseResult& e = results[ToyCase::kE];
  const Eigen::MatrixXd& J = e.jacobian;
  const Eigen::MatrixXd& U = results.undirected_jacobian_at_e;
  const ToyGraph graph = MakeToyExampleGraph(results.config, true);
  MatrixPattern p = EmptyPattern(J.rows(), J.cols());
  p.title = "J, directed (e)";
  for (int r = 0; r < J.rows(); ++r) {
    const Module owner = graph.factors()[e.row_factor[r]].owner;
    for (int c = 0; c < J.cols(); ++c) {
      PatternCell& cell = p.at(r, c);
      if (NonZero(J(r, c))) {
        cell.style = PatternCell::Style::kSolid;
        cell.color = ModuleColor(owner);
      } else if (NonZero(U(r, c))) {
        cell.style = PatternCell::Style::kSolid;
        cell.color = colors::kDirected;
      }
    }
  }
  GroupLabels(&p, e.row_factor, graph);
  return p;
}

MatrixPattern DirectedNormalPattern(const ToyExampleResults& results) {
  const Eigen::MatrixXd& J = results[ToyCase::kE].jacobian;
  const Eigen::MatrixXd& U = results.undirected_jacobian_at_e;
  const Eigen::MatrixXd H = J.transpose() * J;
  const Eigen::MatrixXd Hu = U.transpose() * U;
  MatrixPattern p = EmptyPattern(H.rows(), H.cols());
  p.title = "J'J, directed (e)";
  for (int r = 0; r < H.rows(); ++r) {
    for (int c = 0; c < H.cols(); ++c) {
      PatternCell& cell = p.at(r, c);
      const cv::Scalar& color = ModuleColor(BlockModule(c));
      if (NonZero(H(r, c))) {
        const bool changed =
            std::abs(H(r, c) - Hu(r, c)) > 1e-9 * (1.0 + std::abs(Hu(r, c)));
        cell.style =
            changed ? PatternCell::Style::kHatched : PatternCell::Style::kSolid;
        cell.color = color;
        cell.hatch_color = colors::kDirected;
      } else if (NonZero(Hu(r, c))) {
        cell.style = PatternCell::Style::kSolid;
        cell.color = colors::kDirected;
      }
    }
  }
  BlockLabels(&p);
  return p;
}

MatrixPattern UndirectedNormalPattern(const ToyExampleResults& results) {
  const Eigen::MatrixXd& J = results[ToyCase::kC].jacobian;
  const Eigen::MatrixXd H = J.transpose() * J;
  MatrixPattern p = EmptyPattern(H.rows(), H.cols());
  p.title = "J'J, undirected (c)";
  for (int r = 0; r < H.rows(); ++r) {
    for (int c = 0; c < H.cols(); ++c) {
      if (!NonZero(H(r, c))) continue;
      PatternCell& cell = p.at(r, c);
      const Module mr = BlockModule(r), mc = BlockModule(c);
      cell.style = PatternCell::Style::kSolid;
      cell.color = mr == mc ? ModuleColor(mc) : colors::kAxis;
    }
  }
  BlockLabels(&p);
  return p;
}

cv::Mat DrawToyTrajectoryFigure(const ToyExampleResults& results) {
  std::vector<cv::Mat> panels;
  for (const ToyCaseResult& r : results.cases)
    panels.push_back(DrawPanel(results, r));
  const cv::Mat row = SideBySide(panels);
  return Stacked({TitleStrip(row.cols,
                             "Static 2D toy example (paper Sec. IV, Fig. 3): "
                             "estimation and planning in one problem"),
                  row,
                  LegendStrip(row.cols, TrajectoryLegend())});
}

cv::Mat DrawToySparsityFigure(const ToyExampleResults& results) {
  const cv::Mat row =
      SideBySide({DrawMatrixPattern(DirectedJacobianPattern(results), 30),
                  DrawMatrixPattern(DirectedNormalPattern(results), 30),
                  DrawMatrixPattern(UndirectedNormalPattern(results), 30)},
                 30);
  using K = LegendEntry::Kind;
  const std::vector<LegendEntry> legend = {
      {"estimation", colors::kEstimation, K::kPatch},
      {"planning", colors::kPlanning, K::kPatch},
      {"zeroed by the directed factor r3", colors::kDirected, K::kPatch},
      {"changed by it, still non-zero",
       colors::kEstimation,
       K::kHatchedPatch,
       MarkerShape::kCircle,
       colors::kDirected},
      {"estimation-planning cross term", colors::kAxis, K::kPatch},
  };
  const cv::Mat legend_strip = LegendStrip(std::max(row.cols, 900), legend);
  // Rows of hinges that are inactive at the solution are zero; say so.
  std::string note =
      "Entries with |value| > 1e-12 at the solution; columns: 2 "
      "coordinates per block.";
  const Eigen::MatrixXd& J = results[ToyCase::kE].jacobian;
  const std::vector<int>& rows = results[ToyCase::kE].row_factor;
  for (size_t r = 0; r < rows.size(); ++r) {
    if (J.row(r).cwiseAbs().maxCoeff() <= kNonZero) {
      const ToyGraph graph = MakeToyExampleGraph(results.config, true);
      note += " " + graph.factors()[rows[r]].name.substr(0, 2) +
              " is an inactive hinge (outside the safety margin): zero row.";
    }
  }
  return Stacked({TitleStrip(std::max(row.cols, 900),
                             "Sparsity of the evaluated Jacobian J and of J'J "
                             "(paper Fig. 4): directed vs undirected"),
                  row,
                  legend_strip,
                  TitleStrip(std::max(row.cols, 900), note, 0.5, 1)});
}

}  // namespace dynojepp

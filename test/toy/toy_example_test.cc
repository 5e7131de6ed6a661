#include "dynojepp/toy/toy_example.h"

#include <cmath>
#include <string>

#include "Eigen/Dense"
#include "dynojepp/toy/toy_figures.h"
#include "dynojepp/toy/toy_graph.h"
#include "dynojepp/viz/canvas.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

class ToyExampleTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    results_ = new ToyExampleResults;
    std::string error;
    ok_ = SolveToyExample(ToyExampleConfig(), results_, &error);
    if (!ok_) ADD_FAILURE() << error;
  }
  static void TearDownTestSuite() { delete results_; }
  void SetUp() override { ASSERT_TRUE(ok_); }

  const ToyCaseResult& Case(ToyCase c) const { return (*results_)[c]; }

  static ToyExampleResults* results_;
  static bool ok_;
};

ToyExampleResults* ToyExampleTest::results_ = nullptr;
bool ToyExampleTest::ok_ = false;

// The estimation part alone is linear: x = [m0, X_{k-1}, X_k] (6), residuals
// r1, r2, r5, r6 whitened. Its least-squares solution and (A^T A)^{-1} are
// the independent reference for the estimates and covariances.
struct LinearReference {
  Eigen::Matrix<double, 6, 1> x;
  Eigen::Matrix<double, 6, 6> covariance;
};

LinearReference SolveEstimationByHand(const ToyExampleConfig& c) {
  Eigen::Matrix<double, 8, 6> A = Eigen::Matrix<double, 8, 6>::Zero();
  Eigen::Matrix<double, 8, 1> b;
  const Eigen::Matrix2d I = Eigen::Matrix2d::Identity();
  // Columns: m0 0-1, X_{k-1} 2-3, X_k 4-5.
  A.block<2, 2>(0, 2) = I / c.sigma_prior;
  b.segment<2>(0) = c.prior / c.sigma_prior;
  A.block<2, 2>(2, 2) = -I / c.sigma_odometry;
  A.block<2, 2>(2, 4) = I / c.sigma_odometry;
  b.segment<2>(2) = c.odometry / c.sigma_odometry;
  A.block<2, 2>(4, 0) = I / c.sigma_point;
  A.block<2, 2>(4, 2) = -I / c.sigma_point;
  b.segment<2>(4) = c.point_from_km1 / c.sigma_point;
  A.block<2, 2>(6, 0) = I / c.sigma_point;
  A.block<2, 2>(6, 4) = -I / c.sigma_point;
  b.segment<2>(6) = c.point_from_k / c.sigma_point;
  LinearReference ref;
  const Eigen::Matrix<double, 6, 6> H = A.transpose() * A;
  ref.x = H.ldlt().solve(A.transpose() * b);
  ref.covariance = H.inverse();
  return ref;
}

TEST_F(ToyExampleTest, CaseAEstimatesEqualTheLinearReference) {
  const LinearReference ref = SolveEstimationByHand(results_->config);
  for (ToyCase c : {ToyCase::kA, ToyCase::kE}) {
    for (int b = 0; b < kNumEstimatedToyBlocks; ++b) {
      for (int i = 0; i < 2; ++i) {
        EXPECT_NEAR(Case(c).values[b][i], ref.x[2 * b + i], 1e-9) << b;
        for (int j = 0; j < 2; ++j) {
          EXPECT_NEAR(Case(c).covariances[b](i, j),
                      ref.covariance(2 * b + i, 2 * b + j),
                      1e-12);
        }
      }
    }
  }
}

// Paper: "Compared with (a), this new factor graph yields equivalent
// estimation results and uncertainties".
TEST_F(ToyExampleTest, DirectedEstimatesAndCovariancesEqualCaseA) {
  for (int b = 0; b < kNumEstimatedToyBlocks; ++b) {
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(
          Case(ToyCase::kE).values[b][i], Case(ToyCase::kA).values[b][i], 1e-9);
      for (int j = 0; j < 2; ++j) {
        EXPECT_NEAR(Case(ToyCase::kE).covariances[b](i, j),
                    Case(ToyCase::kA).covariances[b](i, j),
                    1e-9);
      }
    }
  }
}

// Paper: under bidirectional flow the obstacle factors "erroneously alter the
// estimated trajectory" and its uncertainty. Measured with the default
// geometry: X_k moves 0.44 m (4.7 sigma of case (a)) and its variance across
// the motion shrinks from 0.018 to 0.0039 m^2.
TEST_F(ToyExampleTest, UndirectedEstimatesAreDraggedByThePlan) {
  const Eigen::Vector2d xk_a(Case(ToyCase::kA).values[kXk][0],
                             Case(ToyCase::kA).values[kXk][1]);
  const Eigen::Vector2d xk_c(Case(ToyCase::kC).values[kXk][0],
                             Case(ToyCase::kC).values[kXk][1]);
  const double shift = (xk_c - xk_a).norm();
  const double sigma_a = std::sqrt(Case(ToyCase::kA).covariances[kXk](1, 1));
  EXPECT_GT(shift, 0.3);
  EXPECT_GT(shift / sigma_a, 3.0);
  // The shift is towards the side the plan is pushed to (away from the
  // obstacle, -y here).
  EXPECT_LT(xk_c.y(), xk_a.y() - 0.3);
  // Planning information leaks into the estimate's covariance.
  EXPECT_LT(Case(ToyCase::kC).covariances[kXk](1, 1),
            0.5 * Case(ToyCase::kA).covariances[kXk](1, 1));
  EXPECT_GT(std::abs(Case(ToyCase::kC).covariances[kXk](0, 1)), 1e-3);
}

int EstimationColumns() { return 2 * kNumEstimatedToyBlocks; }

// Max |entry| of the estimation-planning block of J^T J.
double CrossTerms(const Eigen::MatrixXd& J) {
  const Eigen::MatrixXd H = J.transpose() * J;
  const int n = EstimationColumns();
  return H.block(0, n, n, H.cols() - n).cwiseAbs().maxCoeff();
}

TEST_F(ToyExampleTest, DirectedNormalEquationsHaveNoCrossTerms) {
  ASSERT_EQ(Case(ToyCase::kE).jacobian.rows(), 14);  // r1..r6 x 2, r7, r8
  ASSERT_EQ(Case(ToyCase::kE).jacobian.cols(), 10);
  EXPECT_EQ(CrossTerms(Case(ToyCase::kE).jacobian), 0.0);
  EXPECT_GT(CrossTerms(Case(ToyCase::kC).jacobian),
            100.0);  // 1/sigma_motion^2 = 400
  EXPECT_GT(CrossTerms(results_->undirected_jacobian_at_e), 100.0);
  // The zeroed entries are exactly r3's X_k columns (its -I / sigma block).
  const Eigen::MatrixXd& J = Case(ToyCase::kE).jacobian;
  const Eigen::MatrixXd diff = results_->undirected_jacobian_at_e - J;
  int zeroed = 0;
  for (int r = 0; r < diff.rows(); ++r) {
    for (int c = 0; c < diff.cols(); ++c) {
      const bool r3_xk = Case(ToyCase::kE).row_factor[r] == 2 && c / 2 == kXk;
      if (r3_xk) {
        EXPECT_EQ(J(r, c), 0.0);
        zeroed += diff(r, c) != 0.0;
      } else {
        EXPECT_EQ(diff(r, c), 0.0) << r << "," << c;
      }
    }
  }
  EXPECT_EQ(zeroed, 2);
}

TEST_F(ToyExampleTest, PlansWithObstacleFactorsClearTheObstacle) {
  EXPECT_LT(Case(ToyCase::kA).clearance, -0.1);
  EXPECT_LT(Case(ToyCase::kA).waypoint_clearance, 0.0);
  EXPECT_GT(Case(ToyCase::kC).clearance, 0.1);
  EXPECT_GT(Case(ToyCase::kE).clearance, 0.1);
}

// The directed plan is the sequential solve's: first-order optimal given the
// estimate.
TEST_F(ToyExampleTest, DirectedPlanIsOptimalGivenTheEstimate) {
  const ToyGraph graph = MakeToyExampleGraph(results_->config, true);
  const double g0 = DownstreamGradient(graph, graph.InitialValues());
  const double g = DownstreamGradient(graph, Case(ToyCase::kE).values);
  EXPECT_LT(g / g0, 1e-8) << g << " / " << g0;
  BlockValues sequential;
  ASSERT_TRUE(SolveSequential(graph, &sequential));
  EXPECT_LT(DownstreamError(graph, Case(ToyCase::kE).values, sequential), 1e-7);
  // The undirected plan is not.
  EXPECT_GT(DownstreamError(graph, Case(ToyCase::kC).values, sequential), 0.01);
}

TEST_F(ToyExampleTest, ReportsStateIterationsAndRejectedSteps) {
  for (const ToyCaseResult& r : results_->cases) {
    EXPECT_EQ(r.report.termination, ceres::CONVERGENCE) << r.label;
    EXPECT_GT(r.report.iterations, 0);
    EXPECT_EQ(r.report.iterations,
              r.report.successful_steps + r.report.unsuccessful_steps);
  }
}

TEST_F(ToyExampleTest, SummaryHoldsTheThreeCases) {
  const JsonValue summary = ToyExampleSummary(*results_);
  const JsonValue* cases = summary.Find("cases");
  ASSERT_NE(cases, nullptr);
  EXPECT_EQ(cases->size(), 3u);
  for (const char* label : {"a", "c", "e"}) {
    const JsonValue* c = cases->Find(label);
    ASSERT_NE(c, nullptr) << label;
    for (const char* key :
         {"estimates", "covariances", "plan", "plan_clearance_m", "solver"}) {
      EXPECT_NE(c->Find(key), nullptr) << label << " " << key;
    }
    const JsonValue* xk = c->Find("estimates")->Find("X_k");
    ASSERT_NE(xk, nullptr);
    ASSERT_EQ(xk->size(), 2u);
    const ToyCase which = label[0] == 'a'   ? ToyCase::kA
                          : label[0] == 'c' ? ToyCase::kC
                                            : ToyCase::kE;
    EXPECT_EQ((*xk)[0].number(), Case(which).values[kXk][0]);
    EXPECT_NE(c->Find("solver")->Find("iterations"), nullptr);
    EXPECT_NE(c->Find("solver")->Find("rejected_steps"), nullptr);
  }
}

TEST_F(ToyExampleTest, SparsityPatternsMarkTheZeroedEntries) {
  const MatrixPattern j = DirectedJacobianPattern(*results_);
  const MatrixPattern h = DirectedNormalPattern(*results_);
  const MatrixPattern u = UndirectedNormalPattern(*results_);
  int red_j = 0, red_h = 0, hatched_h = 0;
  for (const PatternCell& c : j.cells)
    red_j +=
        c.style == PatternCell::Style::kSolid && c.color == colors::kDirected;
  for (const PatternCell& c : h.cells) {
    red_h +=
        c.style == PatternCell::Style::kSolid && c.color == colors::kDirected;
    hatched_h += c.style == PatternCell::Style::kHatched;
  }
  EXPECT_EQ(red_j, 2);      // r3 w.r.t. X_k: the 2 diagonal entries
  EXPECT_EQ(red_h, 4);      // the X_k / X_k+1 cross terms, both triangles
  EXPECT_EQ(hatched_h, 2);  // X_k's own diagonal, reduced by r3's share
  int cross_u = 0;
  for (const PatternCell& c : u.cells)
    cross_u +=
        c.style != PatternCell::Style::kEmpty && c.color == colors::kAxis;
  EXPECT_EQ(cross_u, 4);
  const cv::Mat image = DrawToySparsityFigure(*results_);
  EXPECT_GT(image.cols, 600);
  EXPECT_GT(image.rows, 300);
}

}  // namespace
}  // namespace dynojepp

// The paper's static 2D toy example (Sec. IV, Figs. 3 and 4).
//
// A robot at X_{k-1}, X_k (2D positions) observes a static point m0 from both
// and plans X_{k+1}, X_{k+2} with a constant-velocity model near a static disc
// obstacle. Blocks (and Jacobian columns) in the order of the paper's normal
// equation: m0, X_{k-1}, X_k, X_{k+1}, X_{k+2}. Factors (Jacobian rows), as
// the paper numbers its residuals:
//   r1  prior on X_{k-1}:          X_{k-1} - z_prior                   [2]
//   r2  odometry:                  X_k - X_{k-1} - z_odo               [2]
//   r3  motion model (planning):   X_{k+1} - X_k - v dt                [2]
//   r4  motion model (planning):   X_{k+2} - X_{k+1} - v dt            [2]
//   r5  point measurement at k-1:  m0 - X_{k-1} - z_{k-1}              [2]
//   r6  point measurement at k:    m0 - X_k - z_k                      [2]
//   r7  obstacle hinge on X_{k+1}: max(0, d - |X_{k+1} - o|)           [1]
//   r8  obstacle hinge on X_{k+2}: max(0, d - |X_{k+2} - o|)           [1]
// each whitened by its sigma; d = obstacle radius + safety margin.
//
// Three graphs: (a) without r7, r8 (undirected); (c) with them, undirected;
// (e) with them, r3 directed with source X_k (the flow policy: r3 is a
// planning factor touching the estimated X_k). The paper's claims, checked by
// test/toy/toy_example_test.cc: (e)'s estimates and covariances equal (a)'s;
// (c)'s do not; (e)'s J^T J has no estimation-planning cross terms; the plans
// of (c) and (e) clear the obstacle and (a)'s does not.
#ifndef DYNOJEPP_TOY_TOY_EXAMPLE_H_
#define DYNOJEPP_TOY_TOY_EXAMPLE_H_

#include <array>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "dynojepp/graph/directed_solver.h"
#include "dynojepp/io/json_writer.h"
#include "dynojepp/toy/toy_graph.h"

namespace dynojepp {

// Geometry and noise of the example (metres). The defaults put the obstacle
// on the straight-line plan, so that (a) plans through it and the undirected
// obstacle factors visibly drag the estimate.
struct ToyExampleConfig {
  Eigen::Vector2d prior{0.0, 0.0};  // z_prior of X_{k-1}
  double sigma_prior = 0.1;
  Eigen::Vector2d odometry{1.0, 0.0};  // z_odo
  double sigma_odometry = 0.1;
  Eigen::Vector2d point_from_km1{1.6, 1.25};  // z_{k-1}
  Eigen::Vector2d point_from_k{0.55, 1.15};   // z_k
  double sigma_point = 0.15;
  Eigen::Vector2d step{1.0, 0.0};  // v dt of the constant-velocity model
  double sigma_motion = 0.05;
  Eigen::Vector2d obstacle_center{2.05, 0.15};
  double obstacle_radius = 0.4;
  double safety_margin = 0.25;
  double sigma_obstacle = 0.02;
};

// Indices of the blocks in ToyGraph::blocks() and of the factors r1..r8 in
// ToyGraph::factors() (r7, r8 absent without obstacle factors).
enum ToyBlockIndex { kM0 = 0, kXkm1 = 1, kXk = 2, kXkp1 = 3, kXkp2 = 4 };
constexpr int kNumToyBlocks = 5;
constexpr int kNumEstimatedToyBlocks = 3;  // m0, X_{k-1}, X_k

ToyGraph MakeToyExampleGraph(const ToyExampleConfig& config,
                             bool obstacle_factors);

enum class ToyCase { kA = 0, kC = 1, kE = 2 };

struct ToyCaseResult {
  std::string label;  // "a", "c", "e"
  std::string title;
  bool obstacle_factors = false;
  Flow flow = Flow::kUndirected;
  SolveReport report;
  BlockValues values;  // per block, 2 coordinates
  // Marginal covariances of m0, X_{k-1}, X_k (ceres::Covariance).
  std::array<Eigen::Matrix2d, kNumEstimatedToyBlocks> covariances;
  bool covariance_ok = false;
  // Clearance of the plan: min distance from the obstacle centre to the
  // planned polyline X_k -> X_{k+1} -> X_{k+2}, minus the radius (negative:
  // the plan enters the obstacle), and the same over the waypoints only.
  double clearance = 0.0;
  double waypoint_clearance = 0.0;
  // The Jacobian at the solution from Problem::Evaluate: rows r1..r8 (those
  // present) in order, columns m0 .. X_{k+2}; row_factor[i] = the factor
  // index r(i) - 1 of row i.
  Eigen::MatrixXd jacobian;
  std::vector<int> row_factor;
};

struct ToyExampleResults {
  ToyExampleConfig config;
  std::array<ToyCaseResult, 3> cases;  // indexed by ToyCase
  // Case (e)'s graph evaluated undirected at (e)'s solution: what the
  // directed factor zeroes is the difference to cases[kE].jacobian.
  Eigen::MatrixXd undirected_jacobian_at_e;
  const ToyCaseResult& operator[](ToyCase c) const {
    return cases[static_cast<int>(c)];
  }
};

// Solves the three cases with `options` (default: TightSolverOptions()) and
// the library's default directed policy. Returns false with a message in
// *error if a solve or covariance computation fails.
bool SolveToyExample(const ToyExampleConfig& config,
                     ToyExampleResults* results,
                     std::string* error);

// The Jacobian of `instance`'s problem at its current values (rows: factors
// in graph order, those present; columns: blocks in graph order).
Eigen::MatrixXd EvaluateJacobian(ToyInstance* instance,
                                 std::vector<int>* row_factor);

// The summary written by dynojepp_toy --summary: the configuration and per
// case estimates, covariances, plan, clearance and solver report.
JsonValue ToyExampleSummary(const ToyExampleResults& results);

}  // namespace dynojepp

#endif  // DYNOJEPP_TOY_TOY_EXAMPLE_H_

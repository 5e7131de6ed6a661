// The problems on which the solver policies of graph/directed_solver.h are
// measured, and the measurement itself.
//
// * MakeLineToyGraph(): DESIGN.md §2's 1D toy. Estimation x0, x1: a prior on
//   x0, odometry x0 -> x1, two measurements of a known landmark. Planning
//   x2, x3: constant-velocity motion x1 -> x2 (directed, source x1) and
//   x2 -> x3, hinge obstacles on x2 and x3. The estimation part is linear.
// * MakePoseChainToyGraph(): a nonlinear one. Estimation: six SE(3) poses with
//   a prior, noisy odometry and two position ("GPS") fixes (seeded). Planning:
//   eight planar poses [x, y, theta] with a body-frame constant-velocity
//   model, the first step directed from the last estimated pose (through the
//   SE(3) -> SE(2) map), a directed velocity-continuity factor from the last
//   two estimated poses, two disc obstacles and a goal.
#ifndef DYNOJEPP_TOY_POLICY_PROBLEMS_H_
#define DYNOJEPP_TOY_POLICY_PROBLEMS_H_

#include <string>
#include <vector>

#include "ceres/solver.h"
#include "dynojepp/graph/directed_solver.h"
#include "dynojepp/io/json_writer.h"
#include "dynojepp/toy/toy_graph.h"

namespace dynojepp {

ToyGraph MakeLineToyGraph();
ToyGraph MakePoseChainToyGraph(unsigned seed = 7);

// One directed solve of `graph` from its initial values under `policy`,
// compared with the sequential reference.
struct PolicyMeasurement {
  std::string problem;
  std::string tolerances;  // "ceres_default" or "tight"
  SolveReport report;
  double estimation_error = 0.0;     // vs the estimation-only optimum
  double downstream_error = 0.0;     // vs the sequential solve
  double downstream_gradient = 0.0;  // max |g| given the estimate, at the end
  double downstream_gradient_initial = 0.0;  // the same at the start
};

// Measures every policy on `graph` with Ceres' default tolerances and with
// TightSolverOptions(). Returns false if the reference solve fails.
bool MeasurePolicies(const ToyGraph& graph,
                     std::vector<PolicyMeasurement>* measurements);

// A fixed-width table of the measurements, one line each.
std::string PolicyTable(const std::vector<PolicyMeasurement>& measurements);
// The measurements as a JSON array (for summaries).
JsonValue PolicyJson(const std::vector<PolicyMeasurement>& measurements);

}  // namespace dynojepp

#endif  // DYNOJEPP_TOY_POLICY_PROBLEMS_H_

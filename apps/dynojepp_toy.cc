// The paper's static 2D toy example (Sec. IV, Figs. 3 and 4) and the
// measurement of the directed-solver policies (graph/directed_solver.h).
//
//   dynojepp_toy --out_dir=out --summary=out/toy_summary.json
//
// Prints the estimates and marginal covariances of the three cases, writes
// toy_trajectories.png and toy_sparsity.png to --out_dir and, with --summary,
// a JSON summary (cases and policy measurements).
#include <cstdio>
#include <string>
#include <vector>

#include "dynojepp/io/json_writer.h"
#include "dynojepp/toy/policy_problems.h"
#include "dynojepp/toy/toy_example.h"
#include "dynojepp/toy/toy_figures.h"
#include "dynojepp/viz/canvas.h"
#include "gflags/gflags.h"

DEFINE_string(out_dir, "out", "Directory for the PNG figures.");
DEFINE_string(summary, "", "Write a JSON summary to this file.");
DEFINE_bool(policy_report, true, "Measure and print the solver policies.");

namespace {

const char* kNames[] = {"m0", "X_k-1", "X_k", "X_k+1", "X_k+2"};

void PrintCase(const dynojepp::ToyCaseResult& r) {
  std::printf("%s\n  %s\n", r.title.c_str(), r.report.BriefReport().c_str());
  for (int b = 0; b < dynojepp::kNumToyBlocks; ++b) {
    std::printf(
        "  %-6s = (%+.6f, %+.6f)", kNames[b], r.values[b][0], r.values[b][1]);
    if (b < dynojepp::kNumEstimatedToyBlocks) {
      const Eigen::Matrix2d& c = r.covariances[b];
      std::printf("   cov = [%.6f %+.6f; %+.6f %.6f]",
                  c(0, 0),
                  c(0, 1),
                  c(1, 0),
                  c(1, 1));
    }
    std::printf("\n");
  }
  std::printf("  plan clearance %.3f m (waypoints %.3f m)\n\n",
              r.clearance,
              r.waypoint_clearance);
}

}  // namespace

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "The DynoJEPP toy example and solver-policy measurement");
  gflags::ParseCommandLineFlags(&argc, &argv, true);

  dynojepp::ToyExampleResults results;
  std::string error;
  if (!dynojepp::SolveToyExample(
          dynojepp::ToyExampleConfig(), &results, &error)) {
    std::fprintf(stderr, "dynojepp_toy: %s\n", error.c_str());
    return 1;
  }
  for (const auto& r : results.cases) PrintCase(r);

  const std::string trajectories = FLAGS_out_dir + "/toy_trajectories.png";
  const std::string sparsity = FLAGS_out_dir + "/toy_sparsity.png";
  if (!dynojepp::WritePng(
          trajectories, dynojepp::DrawToyTrajectoryFigure(results), &error) ||
      !dynojepp::WritePng(
          sparsity, dynojepp::DrawToySparsityFigure(results), &error)) {
    std::fprintf(stderr, "dynojepp_toy: %s\n", error.c_str());
    return 1;
  }
  std::printf("wrote %s and %s\n", trajectories.c_str(), sparsity.c_str());

  dynojepp::JsonValue summary = dynojepp::ToyExampleSummary(results);
  if (FLAGS_policy_report) {
    std::vector<dynojepp::PolicyMeasurement> measurements;
    if (!dynojepp::MeasurePolicies(dynojepp::MakeLineToyGraph(),
                                   &measurements) ||
        !dynojepp::MeasurePolicies(dynojepp::MakePoseChainToyGraph(),
                                   &measurements)) {
      std::fprintf(stderr, "dynojepp_toy: a policy reference solve failed\n");
      return 1;
    }
    std::printf("\nDirected solver policies (default: %s)\n%s",
                dynojepp::DirectedPolicyName(dynojepp::kDefaultDirectedPolicy),
                dynojepp::PolicyTable(measurements).c_str());
    summary.Set("solver_policies", dynojepp::PolicyJson(measurements));
  }
  if (!FLAGS_summary.empty()) {
    if (!dynojepp::WriteJsonFile(FLAGS_summary, summary, &error)) {
      std::fprintf(stderr, "dynojepp_toy: %s\n", error.c_str());
      return 1;
    }
    std::printf("wrote %s\n", FLAGS_summary.c_str());
  }
  return 0;
}

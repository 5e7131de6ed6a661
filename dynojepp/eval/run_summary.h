// The summary of one closed-loop run (DESIGN §7): navigation outcome, the
// paper's per-step motion error averaged over the run, ego ATE, clearances,
// path length and the controller's step time; as text, JSON and a per-step
// CSV log.
#ifndef DYNOJEPP_EVAL_RUN_SUMMARY_H_
#define DYNOJEPP_EVAL_RUN_SUMMARY_H_

#include <string>
#include <vector>

#include "dynojepp/eval/run_record.h"
#include "dynojepp/io/json_writer.h"

namespace dynojepp {

// Median, 95th percentile (nearest rank) and maximum; zeros if empty.
struct SampleStats {
  double median = 0.0;
  double p95 = 0.0;
  double max = 0.0;
  int count = 0;
};
SampleStats ComputeSampleStats(std::vector<double> values);

struct RunSummary {
  std::string scenario;
  std::string config;
  double cooperation_weight = 0.0;  // cooperative config only
  unsigned seed = 0;
  std::string status;    // sim::ToString(EpisodeStatus)
  bool success = false;  // reached the goal without collision
  int steps = 0;
  // Per-step motion error averaged over the steps that had one (NaN if no
  // step had an object motion estimate, e.g. static scenarios: "n/a").
  double me_r_deg = 0.0;
  double me_t = 0.0;
  int me_steps = 0;
  // Ego ATE (m) of the trajectory as estimated at the end of the run, and of
  // the online estimates (X_k as estimated at step k); NaN without estimates.
  double ate = 0.0;
  double ate_online = 0.0;
  double min_object_clearance = 0.0;  // footprint gap, m (+inf: no objects)
  double min_static_clearance = 0.0;  // m
  double path_length = 0.0;           // m
  SampleStats step_ms;                // wall time of Controller::Compute
  double mean_iterations = 0.0;
  int colliding_object_id = -1;
};

RunSummary SummarizeRun(const RunRecord& record,
                        const std::string& scenario,
                        const std::string& config,
                        double cooperation_weight,
                        unsigned seed);

JsonValue RunSummaryToJson(const RunSummary& summary);
// A few human-readable lines.
std::string FormatRunSummary(const RunSummary& summary);

// One row per step: k, time, ground-truth and estimated ego pose, the
// estimate's position error, the command, step/solve time, iterations, ME so
// far, nearest-object gap, status. Returns false with *error on failure.
std::string StepLogCsv(const RunRecord& record);
bool WriteStepLogCsv(const std::string& path,
                     const RunRecord& record,
                     std::string* error);

}  // namespace dynojepp

#endif  // DYNOJEPP_EVAL_RUN_SUMMARY_H_

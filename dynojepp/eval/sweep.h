// The randomised safety sweep (issue #9 item 5): seeded random scenarios
// (eval/random_scenarios.h) run closed loop with every configuration, each
// run in its own child process with a wall-time limit, summarised per
// configuration as success / collision / timeout / killed / crash rates
// with 95 % Wilson intervals, and the worst runs as reproducible seeds.
//
// Scenario r of a sweep is (map = maps[r mod #maps], seed = first_seed + r);
// every configuration runs every scenario (paired comparison). A job is one
// (configuration, map, seed); its key "config|seed|map" is what a child
// process gets (--job=<key> --job_csv=<file>, the --isolate protocol of
// eval/experiment_runner.h) and what re-runs it.
//
// Outcomes: success (goal reached, no collision), collision (static or
// object), timeout (the scenario's step cap), killed (the wall-time limit
// of the child), crash (the child exited non-zero or by a signal, or the
// run could not be set up), no_scenario (the generator found no scenario
// for (map, seed): reported, not counted in the rates).
#ifndef DYNOJEPP_EVAL_SWEEP_H_
#define DYNOJEPP_EVAL_SWEEP_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "dynojepp/eval/random_scenarios.h"
#include "dynojepp/sim/simulator.h"

namespace dynojepp {

struct SweepJob {
  std::string config;
  std::uint32_t seed = 0;
  std::string map_path;
  std::string Key() const;  // "config|seed|map_path"
};
bool ParseSweepJobKey(const std::string& key,
                      SweepJob* job,
                      std::string* error);

// Scenario-major: for r in [0, runs), for each config.
std::vector<SweepJob> SweepJobs(const std::vector<std::string>& maps,
                                int runs,
                                std::uint32_t first_seed,
                                const std::vector<std::string>& configs);
// Job j belongs to shard j mod count.
std::vector<SweepJob> ShardSweepJobs(const std::vector<SweepJob>& jobs,
                                     int index,
                                     int count);

enum class SweepOutcome {
  kSuccess,
  kCollision,
  kTimeout,
  kKilled,
  kCrash,
  kNoScenario
};
std::string SweepOutcomeName(SweepOutcome outcome);
bool ParseSweepOutcome(const std::string& name, SweepOutcome* outcome);

struct SweepRow {
  SweepJob job;
  SweepOutcome outcome = SweepOutcome::kCrash;
  std::string detail;  // episode status or error (no commas or newlines)
  int steps = 0;
  int max_steps = 0;
  int num_objects = 0;
  std::string object_kinds;  // "head_on+crossing", "-" if none
  double global_path_length = 0.0;
  double path_length = 0.0;
  double min_object_clearance = 0.0;  // +inf: no objects
  double min_static_clearance = 0.0;
  // The ego's true speed when the episode ended (m/s): a collision at ~0
  // is an object running into a robot that had stopped.
  double final_ego_speed = 0.0;
  int brake_steps = 0;  // steps whose controller status was not "ok"
  int invalid_commands = 0;
  double wall_seconds = 0.0;
};

std::string SweepCsvHeader();              // with newline
std::string SweepRowCsv(const SweepRow&);  // one line, with newline
// Throws ParseError naming path, line and column.
std::vector<SweepRow> ParseSweepCsv(const std::string& text,
                                    const std::string& path);
std::vector<SweepRow> ReadSweepCsv(const std::string& path);

struct SweepOptions {
  sim::SimulatorConfig base;  // sensors etc. (a template scenario's config)
  RandomScenarioOptions generator;
  // The isolate protocol: the executable and the arguments that make it
  // run one job (`<exe> <args...> --job=<key> --job_csv=<file>`).
  std::string executable;
  std::vector<std::string> args;
  int parallel = 1;            // children at a time
  double timeout_seconds = 0;  // per run; <= 0: none
  // Called after each finished job (index among finished, total, row).
  std::function<void(int, int, const SweepRow&)> on_result;
};

// Generates the job's scenario (in this process).
bool SweepScenario(const SweepJob& job,
                   const SweepOptions& options,
                   RandomScenario* scenario,
                   std::string* error);

// Runs one job in this process. Never throws: a failure to set the run up
// is a kCrash row (or kNoScenario) with the reason in detail.
SweepRow RunSweepJob(const SweepJob& job, const SweepOptions& options);

// Runs the jobs in child processes (options.executable), at most
// options.parallel at a time, killing children beyond the time limit, and
// appends every row to csv_path (if not empty) as soon as it is known. A
// killed or crashed child's row gets the scenario's description (objects,
// step cap, path length) from generating it in this process.
// Rows come back in job order. False only if the CSV cannot be written.
bool RunSweepIsolated(const std::vector<SweepJob>& jobs,
                      const SweepOptions& options,
                      const std::string& csv_path,
                      std::vector<SweepRow>* rows,
                      std::string* error);

// Wilson score interval for k successes in n trials, z = 1.96 (95 %):
// (p + z^2/2n -+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n); [0, 1] if n = 0.
struct Interval {
  double lo = 0.0;
  double hi = 1.0;
};
Interval WilsonInterval(int k, int n, double z = 1.959963984540054);

struct SweepConfigStats {
  std::string config;
  int runs = 0;  // rows except no_scenario
  int success = 0, collision = 0, timeout = 0, killed = 0, crash = 0;
  int no_scenario = 0;
  double mean_wall_seconds = 0.0;
  double mean_steps = 0.0;
};
std::vector<SweepConfigStats> SummarizeSweep(
    const std::vector<SweepRow>& rows, const std::vector<std::string>& configs);

// The worst rows first: crash, collision, killed, timeout, then successes by
// smallest clearance (each group by smallest clearance); at most n.
std::vector<SweepRow> WorstSweepRows(const std::vector<SweepRow>& rows, int n);

// The command line that re-runs a job in-process.
std::string ReproduceCommand(const SweepJob& job, const std::string& program);

// The per-config rate table with intervals, the worst cases with their
// re-run commands and the mean wall time per run.
std::string SweepMarkdown(const std::vector<SweepRow>& rows,
                          const std::vector<std::string>& configs,
                          const std::string& program,
                          int worst);

}  // namespace dynojepp

#endif  // DYNOJEPP_EVAL_SWEEP_H_

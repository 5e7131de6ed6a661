// Runs experiment jobs (eval/experiment_table.h) one after the other, each
// an independent RunScenario, appending every result row to a CSV as soon as
// it is known (a killed shard keeps what it finished) and optionally writing
// a picture per run.
#ifndef DYNOJEPP_EVAL_EXPERIMENT_RUNNER_H_
#define DYNOJEPP_EVAL_EXPERIMENT_RUNNER_H_

#include <functional>
#include <string>
#include <vector>

#include "dynojepp/eval/experiment_table.h"

namespace dynojepp {

struct ExperimentRunnerOptions {
  std::string scenario_dir = "data/scenarios";
  std::string csv_path;     // empty: no file
  std::string figures_dir;  // empty: no pictures
  // If set, every job runs in a fresh child process of this executable,
  // called as `<exe> <isolate_args...> --job=<key> --job_csv=<file>` (it must
  // run that one job in-process and write its row to the file). Runs then do
  // not depend on what the parent ran before (the joint step is bitwise
  // reproducible also in one process, test/eval/reproducibility_test.cc;
  // isolation guards against any state a future change might share).
  std::string isolate_executable;
  std::vector<std::string> isolate_args;
  // Called after each job: (index in the list, list size, row).
  std::function<void(int, int, const ResultRow&)> on_result;
};

// One job. False with *error (bad scenario, unknown config).
bool RunExperimentJob(const ExperimentJob& job,
                      const ExperimentRunnerOptions& options,
                      ResultRow* row,
                      std::string* error);

// One job in a child process (options.isolate_executable must be set).
bool RunExperimentJobIsolated(const ExperimentJob& job,
                              const ExperimentRunnerOptions& options,
                              ResultRow* row,
                              std::string* error);

// All jobs in order; stops at the first error (false, *error names the job).
bool RunExperimentJobs(const std::vector<ExperimentJob>& jobs,
                       const ExperimentRunnerOptions& options,
                       std::vector<ResultRow>* rows,
                       std::string* error);

}  // namespace dynojepp

#endif  // DYNOJEPP_EVAL_EXPERIMENT_RUNNER_H_

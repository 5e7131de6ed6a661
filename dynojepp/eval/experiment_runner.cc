#include "dynojepp/eval/experiment_runner.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "dynojepp/eval/child_job.h"
#include "dynojepp/eval/run_outputs.h"
#include "dynojepp/eval/run_scenario.h"
#include "dynojepp/viz/canvas.h"

namespace dynojepp {

bool RunExperimentJob(const ExperimentJob& job,
                      const ExperimentRunnerOptions& options,
                      ResultRow* row,
                      std::string* error) {
  RunSpec spec;
  spec.scenario = job.scenario;
  spec.scenario_dir = options.scenario_dir;
  spec.config = job.config;
  spec.cooperation_weight = job.cooperation_weight;
  spec.repetition = job.repetition;
  RunOutput run;
  const auto t0 = std::chrono::steady_clock::now();
  if (!RunScenario(spec, &run, error)) {
    *error = job.Key() + ": " + *error;
    return false;
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
          .count();
  *row = MakeResultRow(job, run.summary, seconds);
  if (!options.figures_dir.empty()) {
    std::string name = job.Key();
    for (char& c : name) {
      if (c == '/') c = '_';
    }
    if (!MakeDirectories(options.figures_dir, error) ||
        !WritePng(options.figures_dir + "/" + name + ".png",
                  DrawRunFigure(run.map,
                                run.record,
                                run.record.last,
                                FigureOptionsFor(run.summary, 1200)),
                  error)) {
      return false;
    }
  }
  return true;
}

bool RunExperimentJobIsolated(const ExperimentJob& job,
                              const ExperimentRunnerOptions& options,
                              ResultRow* row,
                              std::string* error) {
  ChildJob child;
  switch (child.Start(options.isolate_executable,
                      options.isolate_args,
                      job.Key(),
                      "/tmp/dynojepp_job_XXXXXX")) {
    case ChildJob::State::kNoTempFile:
      *error = "cannot create a temporary file for the job's row";
      return false;
    case ChildJob::State::kSpawnFailed:
      *error = job.Key() + ": cannot start " + options.isolate_executable;
      return false;
    default:
      break;
  }
  child.Wait(/*block=*/true);
  if (!child.succeeded()) {
    *error = job.Key() + ": the child process failed (status " +
             std::to_string(child.status()) + ")";
    return false;
  }
  try {
    const std::vector<ResultRow> rows = ReadResultsCsv(child.csv_path());
    if (rows.size() != 1 || rows[0].job.Key() != job.Key()) {
      *error = job.Key() + ": the child process wrote no row for the job";
      return false;
    }
    *row = rows[0];
  } catch (const ParseError& e) {
    *error = job.Key() + ": " + e.what();
    return false;
  }
  return true;
}

bool RunExperimentJobs(const std::vector<ExperimentJob>& jobs,
                       const ExperimentRunnerOptions& options,
                       std::vector<ResultRow>* rows,
                       std::string* error) {
  std::ofstream csv;
  if (!options.csv_path.empty()) {
    csv.open(options.csv_path);
    if (!csv) {
      *error = options.csv_path + ": cannot open for writing";
      return false;
    }
    csv << ResultsCsvHeader() << std::flush;
  }
  for (size_t i = 0; i < jobs.size(); ++i) {
    ResultRow row;
    const bool ok =
        options.isolate_executable.empty()
            ? RunExperimentJob(jobs[i], options, &row, error)
            : RunExperimentJobIsolated(jobs[i], options, &row, error);
    if (!ok) return false;
    rows->push_back(row);
    if (csv.is_open()) csv << ResultRowCsv(row) << std::flush;
    if (options.on_result) {
      options.on_result(
          static_cast<int>(i), static_cast<int>(jobs.size()), row);
    }
  }
  return true;
}

}  // namespace dynojepp

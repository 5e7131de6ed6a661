#include "dynojepp/eval/experiment_runner.h"

#include <chrono>
#include <cstdio>
#include <fstream>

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
    if (!RunExperimentJob(jobs[i], options, &row, error)) return false;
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

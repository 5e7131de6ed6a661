#include "dynojepp/eval/experiment_runner.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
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

bool RunExperimentJobIsolated(const ExperimentJob& job,
                              const ExperimentRunnerOptions& options,
                              ResultRow* row,
                              std::string* error) {
  char pattern[] = "/tmp/dynojepp_job_XXXXXX";
  const int fd = mkstemp(pattern);
  if (fd < 0) {
    *error = "cannot create a temporary file for the job's row";
    return false;
  }
  close(fd);
  const std::string csv = pattern;
  std::vector<std::string> args = {options.isolate_executable};
  args.insert(
      args.end(), options.isolate_args.begin(), options.isolate_args.end());
  args.push_back("--job=" + job.Key());
  args.push_back("--job_csv=" + csv);
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) {
    *error = job.Key() + ": cannot start " + options.isolate_executable;
    std::remove(csv.c_str());
    return false;
  }
  int status = 0;
  if (waitpid(pid, &status, 0) != pid || !WIFEXITED(status) ||
      WEXITSTATUS(status) != 0) {
    *error = job.Key() + ": the child process failed (status " +
             std::to_string(status) + ")";
    std::remove(csv.c_str());
    return false;
  }
  try {
    const std::vector<ResultRow> rows = ReadResultsCsv(csv);
    std::remove(csv.c_str());
    if (rows.size() != 1 || rows[0].job.Key() != job.Key()) {
      *error = job.Key() + ": the child process wrote no row for the job";
      return false;
    }
    *row = rows[0];
  } catch (const ParseError& e) {
    std::remove(csv.c_str());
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

// The paper's experiment sweep (Sec. VII): Table II (ten experiments x
// undirected / directed / decoupled) and C-DynoJEPP vs DynoJEPP on the
// reactive experiment over the ten cooperation weights, with repetitions,
// sharding (--shard i/n) and merging of shard CSVs (--merge). Writes the
// results CSV and the markdown tables. All logic is in dynojepp/eval/.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "dynojepp/eval/experiment_runner.h"
#include "dynojepp/eval/experiment_table.h"
#include "dynojepp/eval/run_outputs.h"
#include "dynojepp/io/key_value_file.h"
#include "dynojepp/io/text_file.h"
#include "gflags/gflags.h"
#include "job_flags.h"

#ifndef DYNOJEPP_DATA_DIR
#define DYNOJEPP_DATA_DIR "data"
#endif

DEFINE_int32(seeds,
             1,
             "repetitions per (scenario, config, weight); repetition r uses "
             "simulator seed = scenario seed + r");
DEFINE_string(configs,
              "undirected,directed,decoupled",
              "Table II configurations");
DEFINE_string(scenarios,
              "",
              "comma-separated Table II scenarios (default exp01..exp10)");
DEFINE_string(only, "", "'table' or 'cooperation' to run one part only");
DEFINE_string(cooperation_scenario,
              "exp03_reactive",
              "scenario of the C-DynoJEPP comparison");
DEFINE_string(cooperation_baseline,
              "directed",
              "the DynoJEPP configuration it is compared with");
DEFINE_string(scenario_dir,
              DYNOJEPP_DATA_DIR "/scenarios",
              "where scenario names are looked up");
DEFINE_string(out_dir, "out/experiments", "output directory");
DEFINE_string(merge,
              "",
              "comma-separated result CSVs: merge them and write the tables "
              "(runs nothing)");
DEFINE_string(figures_dir, "", "if set, a picture per run");
DEFINE_bool(isolate,
            true,
            "run every job in a fresh child process (reproducible results "
            "independent of the job order)");

int main(int argc, char** argv) {
  gflags::SetUsageMessage("the paper's experiment sweep");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  using namespace dynojepp;
  std::string error;
  const std::vector<std::string> configs = SplitList(FLAGS_configs);

  if (!FLAGS_job.empty()) {
    // A child of --isolate: one job, its row to --job_csv.
    ExperimentJob job;
    ResultRow row;
    ExperimentRunnerOptions options;
    options.scenario_dir = FLAGS_scenario_dir;
    options.figures_dir = FLAGS_figures_dir;
    if (!ParseJobKey(FLAGS_job, &job, &error) ||
        !RunExperimentJob(job, options, &row, &error)) {
      std::fprintf(stderr, "%s\n", error.c_str());
      return 1;
    }
    return WriteTextFile(FLAGS_job_csv, ResultsCsvHeader() + ResultRowCsv(row))
               ? 0
               : 1;
  }

  // (Not for a child, which writes only --job_csv: it used to leave an empty
  // out/experiments wherever it ran.)
  if (!MakeDirectories(FLAGS_out_dir, &error)) {
    std::fprintf(stderr, "%s\n", error.c_str());
    return 1;
  }
  std::vector<ResultRow> rows;
  std::string csv_path;
  if (!FLAGS_merge.empty()) {
    std::vector<std::vector<ResultRow>> shards;
    try {
      for (const std::string& path : SplitList(FLAGS_merge)) {
        shards.push_back(ReadResultsCsv(path));
      }
      rows = MergeResults(shards);
    } catch (const ParseError& e) {
      std::fprintf(stderr, "%s\n", e.what());
      return 1;
    }
    csv_path = FLAGS_out_dir + "/results.csv";
    std::string text = ResultsCsvHeader();
    for (const ResultRow& r : rows) text += ResultRowCsv(r);
    if (!WriteTextFile(csv_path, text)) {
      std::fprintf(stderr, "%s: cannot write\n", csv_path.c_str());
      return 1;
    }
    std::printf("merged %zu rows from %zu files into %s\n",
                rows.size(),
                shards.size(),
                csv_path.c_str());
  } else {
    int shard = 0, shards = 1;
    if (!ParseShard(FLAGS_shard, &shard, &shards, &error) || FLAGS_seeds < 1) {
      std::fprintf(stderr,
                   "%s\n",
                   FLAGS_seeds < 1 ? "--seeds must be >= 1" : error.c_str());
      return 1;
    }
    ExperimentPlan plan;
    plan.repetitions = FLAGS_seeds;
    plan.configs = configs;
    if (!FLAGS_scenarios.empty()) plan.scenarios = SplitList(FLAGS_scenarios);
    plan.table = FLAGS_only != "cooperation";
    plan.cooperation = FLAGS_only != "table";
    plan.cooperation_scenario = FLAGS_cooperation_scenario;
    plan.cooperation_baseline = FLAGS_cooperation_baseline;
    const std::vector<ExperimentJob> all = ExperimentJobs(plan);
    const std::vector<ExperimentJob> jobs = ShardJobs(all, shard, shards);
    std::printf("shard %d/%d: %zu of %zu jobs\n",
                shard,
                shards,
                jobs.size(),
                all.size());
    if (FLAGS_dry_run) {
      for (const ExperimentJob& j : jobs)
        std::printf("  %s\n", j.Key().c_str());
      return 0;
    }
    csv_path = FLAGS_out_dir + "/results" +
               (shards > 1 ? "_shard" + std::to_string(shard) + "of" +
                                 std::to_string(shards)
                           : "") +
               ".csv";
    ExperimentRunnerOptions options;
    options.scenario_dir = FLAGS_scenario_dir;
    options.csv_path = csv_path;
    options.figures_dir = FLAGS_figures_dir;
    if (FLAGS_isolate) {
      options.isolate_executable = "/proc/self/exe";
      options.isolate_args = {"--scenario_dir=" + FLAGS_scenario_dir,
                              "--figures_dir=" + FLAGS_figures_dir};
    }
    options.on_result = [](int i, int n, const ResultRow& r) {
      std::printf(
          "[%d/%d] %-40s %-14s %4d steps  ME_r %6.2f deg  ME_t %.3f m  gap "
          "%.2f m  %.1f s\n",
          i + 1,
          n,
          r.job.Key().c_str(),
          r.status.c_str(),
          r.steps,
          r.me_r_deg,
          r.me_t,
          r.min_object_clearance,
          r.wall_seconds);
      std::fflush(stdout);
    };
    if (!RunExperimentJobs(jobs, options, &rows, &error)) {
      std::fprintf(stderr, "%s\n", error.c_str());
      return 1;
    }
    std::printf("results in %s\n", csv_path.c_str());
    if (shards > 1) {
      std::printf(
          "merge the shards with --merge=<all shard CSVs> for the tables\n");
      return 0;
    }
  }
  const std::string md =
      "## Table II (this implementation)\n\n" + TableIIMarkdown(rows, configs) +
      "\n## C-DynoJEPP vs DynoJEPP (reactive experiment 3)\n\n" +
      CooperationMarkdown(rows);
  const std::string md_path = FLAGS_out_dir + "/tables.md";
  if (!WriteTextFile(md_path, md)) {
    std::fprintf(stderr, "%s: cannot write\n", md_path.c_str());
    return 1;
  }
  std::printf("\n%s\ntables in %s\n", md.c_str(), md_path.c_str());
  return 0;
}

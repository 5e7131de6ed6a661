// The randomised safety sweep (issue #9 item 5): --runs seeded random
// scenarios on the warehouse maps, each run by every --configs entry in its
// own child process (wall-time limit --timeout_s), sharded with --shard i/n
// and --jobs children at a time; writes sweep.csv and sweep.md (rates with
// 95 % Wilson intervals, worst runs with their re-run command). --merge
// joins shard CSVs; --replay re-runs one (config, map, seed) in-process.
// All logic is in dynojepp/eval/sweep.h and random_scenarios.h.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "dynojepp/eval/experiment_table.h"
#include "dynojepp/eval/random_scenarios.h"
#include "dynojepp/eval/run_outputs.h"
#include "dynojepp/eval/sweep.h"
#include "dynojepp/io/key_value_file.h"
#include "dynojepp/io/text_file.h"
#include "dynojepp/sim/scenario.h"
#include "gflags/gflags.h"
#include "job_flags.h"

#ifndef DYNOJEPP_DATA_DIR
#define DYNOJEPP_DATA_DIR "data"
#endif

DEFINE_int32(runs, 10, "random scenarios (each run by every config)");
DEFINE_string(configs, "undirected,directed,decoupled", "configurations");
DEFINE_string(maps,
              "",
              "comma-separated map_server YAMLs (default: data/maps/"
              "warehouse.yaml and the real warehouse maps of "
              "../shared/data/maps when present)");
DEFINE_uint32(first_seed, 1, "scenario r has seed first_seed + r");
DEFINE_int32(jobs, 1, "child processes at a time");
DEFINE_double(timeout_s, 600, "wall-time limit per run (s); <= 0: none");
DEFINE_string(template_scenario,
              DYNOJEPP_DATA_DIR "/scenarios/exp03_head_on.yaml",
              "scenario whose sensor, noise and ego settings every random "
              "scenario uses");
DEFINE_double(min_path, 3.0, "shortest global path (m)");
DEFINE_double(max_path, 8.0, "longest global path (m)");
DEFINE_int32(max_objects, 3, "objects per scenario: uniform in 0..max");
DEFINE_int32(step_cap, 400, "largest max_steps of a scenario");
DEFINE_string(out_dir, "out/sweep", "output directory");
DEFINE_int32(worst, 10, "worst runs listed");
DEFINE_string(merge, "", "comma-separated sweep CSVs: merge and report");
DEFINE_bool(replay, false, "run --config on (--map, --seed) in-process");
DEFINE_string(config, "directed", "--replay: the configuration");
DEFINE_string(map, "", "--replay: the map");
DEFINE_uint32(seed, 0, "--replay: the scenario seed");
DEFINE_string(write_scenario,
              "",
              "--replay: also write the scenario file here (runs with "
              "dynojepp_sim)");

namespace {

std::vector<std::string> DefaultMaps() {
  std::vector<std::string> maps = {DYNOJEPP_DATA_DIR "/maps/warehouse.yaml"};
  const std::string shared = DYNOJEPP_DATA_DIR "/../../shared/data/maps";
  for (const char* m :
       {"/nav2/warehouse.yaml", "/aws_small_warehouse/map.yaml"}) {
    if (std::filesystem::exists(shared + m)) maps.push_back(shared + m);
  }
  return maps;
}

std::string Absolute(const std::string& path) {
  std::error_code ec;
  const std::filesystem::path p = std::filesystem::weakly_canonical(path, ec);
  return ec ? path : p.string();
}

// The flags that fix the scenarios (also given to every child).
std::vector<std::string> ScenarioFlags() {
  return {"--template_scenario=" + Absolute(FLAGS_template_scenario),
          "--min_path=" + std::to_string(FLAGS_min_path),
          "--max_path=" + std::to_string(FLAGS_max_path),
          "--max_objects=" + std::to_string(FLAGS_max_objects),
          "--step_cap=" + std::to_string(FLAGS_step_cap)};
}

std::string Program(const char* argv0) {
  std::string p = argv0;
  for (const std::string& f : ScenarioFlags()) p += " " + f;
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  gflags::SetUsageMessage("randomised closed-loop safety sweep");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  using namespace dynojepp;
  std::string error;
  const std::vector<std::string> configs = SplitList(FLAGS_configs);
  const std::string program = Program(argv[0]);

  SweepOptions options;
  try {
    options.base = sim::ReadScenario(FLAGS_template_scenario).config;
  } catch (const ParseError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  options.generator.min_path_length = FLAGS_min_path;
  options.generator.max_path_length = FLAGS_max_path;
  options.generator.max_objects = FLAGS_max_objects;
  options.generator.step_cap = FLAGS_step_cap;

  if (!FLAGS_job.empty()) {
    SweepJob job;
    if (!ParseSweepJobKey(FLAGS_job, &job, &error)) {
      std::fprintf(stderr, "%s\n", error.c_str());
      return 1;
    }
    const SweepRow row = RunSweepJob(job, options);
    return WriteTextFile(FLAGS_job_csv, SweepCsvHeader() + SweepRowCsv(row))
               ? 0
               : 1;
  }

  if (FLAGS_replay) {
    SweepJob job;
    job.config = FLAGS_config;
    job.seed = FLAGS_seed;
    job.map_path = Absolute(FLAGS_map.empty() ? DefaultMaps()[0] : FLAGS_map);
    RandomScenario scenario;
    if (!SweepScenario(job, options, &scenario, &error)) {
      std::fprintf(stderr, "%s\n", error.c_str());
      return 1;
    }
    if (!FLAGS_write_scenario.empty() &&
        !WriteTextFile(FLAGS_write_scenario,
                       ScenarioFileText(scenario.scenario))) {
      std::fprintf(stderr, "%s: cannot write\n", FLAGS_write_scenario.c_str());
      return 1;
    }
    std::printf("%s", ScenarioFileText(scenario.scenario).c_str());
    const SweepRow row = RunSweepJob(job, options);
    std::printf("\n%s%s", SweepCsvHeader().c_str(), SweepRowCsv(row).c_str());
    return row.outcome == SweepOutcome::kCrash ? 1 : 0;
  }

  if (!MakeDirectories(FLAGS_out_dir, &error)) {
    std::fprintf(stderr, "%s\n", error.c_str());
    return 1;
  }
  std::vector<SweepRow> rows;
  std::string csv_path = FLAGS_out_dir + "/sweep.csv";
  if (!FLAGS_merge.empty()) {
    try {
      for (const std::string& path : SplitList(FLAGS_merge)) {
        const std::vector<SweepRow> shard = ReadSweepCsv(path);
        rows.insert(rows.end(), shard.begin(), shard.end());
      }
    } catch (const ParseError& e) {
      std::fprintf(stderr, "%s\n", e.what());
      return 1;
    }
    std::string text = SweepCsvHeader();
    for (const SweepRow& r : rows) text += SweepRowCsv(r);
    if (!WriteTextFile(csv_path, text)) {
      std::fprintf(stderr, "%s: cannot write\n", csv_path.c_str());
      return 1;
    }
  } else {
    int shard = 0, shards = 1;
    if (!ParseShard(FLAGS_shard, &shard, &shards, &error) || FLAGS_runs < 1) {
      std::fprintf(stderr,
                   "%s\n",
                   FLAGS_runs < 1 ? "--runs must be >= 1" : error.c_str());
      return 1;
    }
    std::vector<std::string> maps =
        FLAGS_maps.empty() ? DefaultMaps() : SplitList(FLAGS_maps);
    for (std::string& m : maps) m = Absolute(m);
    const std::vector<SweepJob> all =
        SweepJobs(maps, FLAGS_runs, FLAGS_first_seed, configs);
    const std::vector<SweepJob> jobs = ShardSweepJobs(all, shard, shards);
    std::printf("shard %d/%d: %zu of %zu jobs, maps:",
                shard,
                shards,
                jobs.size(),
                all.size());
    for (const std::string& m : maps) std::printf(" %s", m.c_str());
    std::printf("\n");
    if (FLAGS_dry_run) {
      for (const SweepJob& j : jobs) std::printf("  %s\n", j.Key().c_str());
      return 0;
    }
    if (shards > 1) {
      csv_path = FLAGS_out_dir + "/sweep_shard" + std::to_string(shard) + "of" +
                 std::to_string(shards) + ".csv";
    }
    options.executable = "/proc/self/exe";
    options.args = ScenarioFlags();
    options.parallel = FLAGS_jobs;
    options.timeout_seconds = FLAGS_timeout_s;
    options.on_result = [](int i, int n, const SweepRow& r) {
      std::printf(
          "[%d/%d] %-60s %-11s %-16s %4d/%-4d steps  gap %.2f m  %.1f s\n",
          i,
          n,
          r.job.Key().c_str(),
          SweepOutcomeName(r.outcome).c_str(),
          r.detail.c_str(),
          r.steps,
          r.max_steps,
          std::min(r.min_object_clearance, r.min_static_clearance),
          r.wall_seconds);
      std::fflush(stdout);
    };
    if (!RunSweepIsolated(jobs, options, csv_path, &rows, &error)) {
      std::fprintf(stderr, "%s\n", error.c_str());
      return 1;
    }
  }
  const std::string md = "## Randomised safety sweep\n\n" +
                         SweepMarkdown(rows, configs, program, FLAGS_worst);
  const std::string md_path = csv_path.substr(0, csv_path.size() - 4) + ".md";
  if (!WriteTextFile(md_path, md)) {
    std::fprintf(stderr, "%s: cannot write\n", md_path.c_str());
    return 1;
  }
  std::printf("\n%s\nresults in %s and %s\n",
              md.c_str(),
              csv_path.c_str(),
              md_path.c_str());
  return 0;
}

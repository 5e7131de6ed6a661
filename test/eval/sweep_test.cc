#include "dynojepp/eval/sweep.h"

#include <cmath>
#include <string>
#include <vector>

#include "dynojepp/io/key_value_file.h"
#include "dynojepp/sim/scenario.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

using ::testing::HasSubstr;

const std::string kSource = DYNOJEPP_SOURCE_DIR;

// Hand-computed with z = 1.96: k = 8, n = 10: p = 0.8, z^2/n = 0.38416,
// centre = (0.8 + 0.19208) / 1.38416 = 0.716738, half = 1.96 sqrt(0.016 +
// 0.009604) / 1.38416 = 0.226585 -> [0.490153, 0.943323]. k = 0, n = 10:
// [0, 0.38416 / 1.38416 = 0.277540]. k = n = 20: [1 - 0.161133, 1].
TEST(Wilson, MatchesHandComputedValues) {
  Interval ci = WilsonInterval(8, 10, 1.96);
  EXPECT_NEAR(ci.lo, 0.490153, 1e-5);
  EXPECT_NEAR(ci.hi, 0.943323, 1e-5);
  ci = WilsonInterval(0, 10, 1.96);
  EXPECT_NEAR(ci.lo, 0.0, 1e-12);
  EXPECT_NEAR(ci.hi, 0.277540, 1e-5);
  ci = WilsonInterval(20, 20, 1.96);
  EXPECT_NEAR(ci.lo, 1.0 - 3.8416 / 20 / (1.0 + 3.8416 / 20), 1e-9);
  EXPECT_NEAR(ci.hi, 1.0, 1e-12);
  ci = WilsonInterval(0, 0);
  EXPECT_EQ(ci.lo, 0.0);
  EXPECT_EQ(ci.hi, 1.0);
  // Symmetric in k <-> n - k, and narrows with n.
  const Interval a = WilsonInterval(3, 10), b = WilsonInterval(7, 10);
  EXPECT_NEAR(a.lo, 1.0 - b.hi, 1e-12);
  EXPECT_LT(WilsonInterval(60, 200).hi - WilsonInterval(60, 200).lo,
            a.hi - a.lo);
}

TEST(SweepJobs, KeysRoundTripAndShardsPartition) {
  const std::vector<SweepJob> jobs =
      SweepJobs({"/m/a.yaml", "/m/b.yaml"}, 5, 100, {"directed", "decoupled"});
  ASSERT_EQ(jobs.size(), 10u);
  EXPECT_EQ(jobs[0].Key(), "directed|100|/m/a.yaml");
  EXPECT_EQ(jobs[1].Key(), "decoupled|100|/m/a.yaml");
  EXPECT_EQ(jobs[2].Key(), "directed|101|/m/b.yaml");
  EXPECT_EQ(jobs[9].Key(), "decoupled|104|/m/a.yaml");
  for (const SweepJob& j : jobs) {
    SweepJob back;
    std::string error;
    ASSERT_TRUE(ParseSweepJobKey(j.Key(), &back, &error)) << error;
    EXPECT_EQ(back.Key(), j.Key());
  }
  SweepJob bad;
  std::string error;
  EXPECT_FALSE(ParseSweepJobKey("directed|x|/m", &bad, &error));
  EXPECT_FALSE(ParseSweepJobKey("directed|1", &bad, &error));
  EXPECT_THAT(error, HasSubstr("config|seed|map"));
  std::vector<std::string> keys;
  for (int i = 0; i < 3; ++i) {
    for (const SweepJob& j : ShardSweepJobs(jobs, i, 3))
      keys.push_back(j.Key());
  }
  EXPECT_EQ(keys.size(), jobs.size());
  std::sort(keys.begin(), keys.end());
  EXPECT_EQ(std::unique(keys.begin(), keys.end()), keys.end());
}

SweepRow Row(const std::string& config,
             std::uint32_t seed,
             SweepOutcome outcome,
             double gap) {
  SweepRow r;
  r.job.config = config;
  r.job.seed = seed;
  r.job.map_path = "/m/a.yaml";
  r.outcome = outcome;
  r.detail = SweepOutcomeName(outcome);
  r.steps = 10 + static_cast<int>(seed);
  r.max_steps = 100;
  r.min_object_clearance = gap;
  r.min_static_clearance = 1.0;
  r.wall_seconds = 2.0;
  r.object_kinds = "head_on";
  return r;
}

TEST(SweepRows, CsvRoundTripsAndRejectsBadInput) {
  std::vector<SweepRow> rows = {Row("directed", 1, SweepOutcome::kSuccess, 0.4),
                                Row("directed", 2, SweepOutcome::kCrash, NAN)};
  rows[0].min_object_clearance = INFINITY;
  rows[1].detail = "exit status 3, core, dumped";  // commas are replaced
  std::string text = SweepCsvHeader();
  for (const SweepRow& r : rows) text += SweepRowCsv(r);
  const std::vector<SweepRow> back = ParseSweepCsv(text, "s.csv");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].job.Key(), rows[0].job.Key());
  EXPECT_TRUE(std::isinf(back[0].min_object_clearance));
  EXPECT_TRUE(std::isnan(back[1].min_object_clearance));
  EXPECT_EQ(back[1].outcome, SweepOutcome::kCrash);
  EXPECT_EQ(back[1].detail, "exit status 3; core; dumped");
  EXPECT_EQ(SweepRowCsv(back[0]), SweepRowCsv(rows[0]));
  EXPECT_THROW(ParseSweepCsv("a,b\n", "s.csv"), ParseError);
  try {
    ParseSweepCsv(SweepCsvHeader() +
                      "directed,1,/m,success,x,ten,1,0,-,1,1,1,"
                      "1,0,0,0,1\n",
                  "s.csv");
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_THAT(e.what(),
                HasSubstr("s.csv:2: column steps: 'ten' is not a number"));
  }
  // A negative seed used to wrap around to 4294967295.
  try {
    ParseSweepCsv(SweepCsvHeader() +
                      "directed,-1,/m,success,x,1,1,0,-,1,1,1,"
                      "1,0,0,0,1\n",
                  "s.csv");
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_THAT(
        e.what(),
        HasSubstr("s.csv:2: column seed: '-1' is outside [0, 4294967295]"));
  }
  try {
    ParseSweepCsv(SweepCsvHeader() +
                      "directed,1,/m,flying,x,1,1,0,-,1,1,1,"
                      "1,0,0,0,1\n",
                  "s.csv");
    FAIL();
  } catch (const ParseError& e) {
    EXPECT_THAT(e.what(),
                HasSubstr("column outcome: unknown outcome 'flying'"));
  }
}

TEST(SweepRows, SummaryWorstCasesAndMarkdown) {
  const std::vector<SweepRow> rows = {
      Row("directed", 1, SweepOutcome::kSuccess, 0.4),
      Row("directed", 2, SweepOutcome::kSuccess, 0.1),
      Row("directed", 3, SweepOutcome::kTimeout, 0.5),
      Row("directed", 4, SweepOutcome::kCollision, -0.01),
      Row("decoupled", 1, SweepOutcome::kSuccess, 0.3),
      Row("decoupled", 2, SweepOutcome::kKilled, NAN),
      Row("decoupled", 3, SweepOutcome::kNoScenario, NAN),
  };
  const std::vector<SweepConfigStats> s =
      SummarizeSweep(rows, {"directed", "decoupled"});
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].runs, 4);
  EXPECT_EQ(s[0].success, 2);
  EXPECT_EQ(s[0].timeout, 1);
  EXPECT_EQ(s[0].collision, 1);
  EXPECT_EQ(s[1].runs, 2);  // no_scenario is not a run
  EXPECT_EQ(s[1].killed, 1);
  EXPECT_EQ(s[1].no_scenario, 1);
  EXPECT_DOUBLE_EQ(s[0].mean_steps, (11 + 12 + 13 + 14) / 4.0);
  const std::vector<SweepRow> w = WorstSweepRows(rows, 4);
  ASSERT_EQ(w.size(), 4u);
  EXPECT_EQ(w[0].outcome, SweepOutcome::kCollision);
  EXPECT_EQ(w[1].outcome, SweepOutcome::kKilled);
  EXPECT_EQ(w[2].outcome, SweepOutcome::kTimeout);
  EXPECT_EQ(w[3].job.seed, 2u);  // the success with the smallest gap
  const std::string md = SweepMarkdown(
      rows, {"directed", "decoupled"}, "dynojepp_sweep --max_path=8", 3);
  EXPECT_THAT(md, HasSubstr("| directed | 4 | 2 (50.0% [15.0, 85.0])"));
  EXPECT_THAT(md, HasSubstr("1 job(s) had no scenario"));
  EXPECT_THAT(md, HasSubstr("| directed | 4 | m/a.yaml | collision |"));
  EXPECT_THAT(md,
              HasSubstr("`dynojepp_sweep --max_path=8 --replay "
                        "--config=directed --seed=4 --map=/m/a.yaml`"));
}

// The isolation machinery with shell children: a good row, a crash (exit
// status), a signal and a hang beyond the time limit, two at a time.
TEST(SweepIsolated, ClassifiesChildOutcomes) {
  const std::string good_row =
      "directed,1,/m/"
      "a.yaml,success,reached_goal,12,100,0,-,3,3,inf,0.5,0.2,0,0,1";
  // $1 = --job=<key>, $2 = --job_csv=<file>.
  const std::string script =
      "key=${1#--job=}; csv=${2#--job_csv=}; seed=$(echo $key | cut -d'|' "
      "-f2); case $seed in "
      "1) printf '%s' \"$HEADER\" > $csv; echo '" +
      good_row +
      "' >> $csv;; "
      "2) exit 3;; "
      "3) kill -SEGV $$;; "
      "4) exec sleep 30;; "
      "esac";
  SweepOptions options;
  options.executable = "/bin/sh";
  options.args = {"-c", script, "sh"};
  options.parallel = 2;
  options.timeout_seconds = 1.0;
  setenv("HEADER", SweepCsvHeader().c_str(), 1);
  std::vector<SweepJob> jobs = SweepJobs({"/m/a.yaml"}, 4, 1, {"directed"});
  // The crashing job on a real map: the parent describes its scenario.
  jobs[1].map_path = kSource + "/data/maps/warehouse.yaml";
  options.base =
      sim::ReadScenario(kSource + "/data/scenarios/exp03_head_on.yaml").config;
  std::vector<SweepRow> rows;
  std::string error;
  const std::string csv = ::testing::TempDir() + "/sweep_isolated.csv";
  ASSERT_TRUE(RunSweepIsolated(jobs, options, csv, &rows, &error)) << error;
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[0].outcome, SweepOutcome::kSuccess);
  EXPECT_EQ(rows[0].steps, 12);
  EXPECT_DOUBLE_EQ(rows[0].final_ego_speed, 0.2);
  EXPECT_EQ(rows[1].outcome, SweepOutcome::kCrash);
  EXPECT_EQ(rows[1].detail, "exit status 3");
  EXPECT_GT(rows[1].max_steps, 0);
  EXPECT_GT(rows[1].global_path_length, 0.0);
  EXPECT_EQ(rows[2].max_steps, 0);  // no such map: left undescribed
  EXPECT_EQ(rows[2].outcome, SweepOutcome::kCrash);
  EXPECT_EQ(rows[2].detail, "killed by signal 11");
  EXPECT_EQ(rows[3].outcome, SweepOutcome::kKilled);
  // Every row is in the CSV (in completion order).
  EXPECT_EQ(ReadSweepCsv(csv).size(), 4u);
}

// One job in-process end to end with the (fast) blind route controller:
// the scenario is generated, run and classified; a bad map or config is a
// crash row, not an exception.
TEST(SweepJob, RunsInProcessAndReportsSetupErrors) {
  SweepOptions options;
  options.base =
      sim::ReadScenario(kSource + "/data/scenarios/exp03_head_on.yaml").config;
  options.generator.step_cap = 60;
  SweepJob job;
  job.config = "route";
  job.seed = 5;
  job.map_path = kSource + "/data/maps/warehouse.yaml";
  const SweepRow row = RunSweepJob(job, options);
  EXPECT_NE(row.outcome, SweepOutcome::kCrash) << row.detail;
  EXPECT_NE(row.outcome, SweepOutcome::kNoScenario) << row.detail;
  EXPECT_GT(row.steps, 0);
  EXPECT_LE(row.steps, 60);
  EXPECT_GT(row.global_path_length, 0.0);
  job.config = "no_such_config";
  EXPECT_EQ(RunSweepJob(job, options).outcome, SweepOutcome::kCrash);
  EXPECT_THAT(RunSweepJob(job, options).detail,
              HasSubstr("unknown controller"));
  job.config = "route";
  job.map_path = "/nonexistent/map.yaml";
  EXPECT_EQ(RunSweepJob(job, options).outcome, SweepOutcome::kCrash);
}

}  // namespace
}  // namespace dynojepp

#include "dynojepp/eval/experiment_table.h"

#include <cmath>
#include <set>
#include <string>

#include "dynojepp/io/key_value_file.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

using ::testing::HasSubstr;

TEST(ExperimentJobs, TheSweepOfThePaper) {
  ExperimentPlan plan;
  plan.repetitions = 2;
  const std::vector<ExperimentJob> jobs = ExperimentJobs(plan);
  // 10 experiments x 3 configs x 2 + (baseline + 10 weights) x 2.
  EXPECT_EQ(jobs.size(), 60u + 22u);
  std::set<std::string> keys;
  for (const auto& j : jobs) keys.insert(j.Key());
  EXPECT_EQ(keys.size(), jobs.size());
  EXPECT_EQ(jobs.front().Key(), "table/exp01_static_boxes/undirected/w0/r0");
  EXPECT_EQ(jobs.back().Key(),
            "cooperation/exp03_reactive/cooperative/w0.5/r1");
  EXPECT_EQ(PaperCooperationWeights().size(), 10u);
  EXPECT_EQ(ExperimentNumber("exp07_turn_into_aisle"), 7);
  EXPECT_EQ(ExperimentNumber("data/scenarios/exp10_wait_crossing.yaml"), 10);
  EXPECT_EQ(ExperimentNumber("warehouse"), 0);
}

TEST(ExperimentJobs, ShardsPartitionTheListExactly) {
  ExperimentPlan plan;
  plan.repetitions = 3;
  const std::vector<ExperimentJob> jobs = ExperimentJobs(plan);
  for (int n : {1, 2, 3, 7, 200}) {
    std::multiset<std::string> seen;
    size_t total = 0;
    for (int i = 0; i < n; ++i) {
      const auto shard = ShardJobs(jobs, i, n);
      total += shard.size();
      // Balanced: sizes differ by at most one.
      EXPECT_LE(shard.size(), jobs.size() / n + 1);
      EXPECT_GE(shard.size(), jobs.size() / n);
      for (const auto& j : shard) seen.insert(j.Key());
    }
    EXPECT_EQ(total, jobs.size()) << n;
    for (const auto& j : jobs) EXPECT_EQ(seen.count(j.Key()), 1u) << n;
  }
}

TEST(ExperimentJobs, KeysParseBack) {
  ExperimentPlan plan;
  plan.repetitions = 2;
  std::vector<ExperimentJob> jobs = ExperimentJobs(plan);
  jobs.push_back({"table", "/tmp/a/exp03_short.yaml", "route", 0.0, 12});
  for (const ExperimentJob& j : jobs) {
    ExperimentJob back;
    std::string error;
    ASSERT_TRUE(ParseJobKey(j.Key(), &back, &error)) << error;
    EXPECT_EQ(back.Key(), j.Key());
    EXPECT_EQ(back.group, j.group);
    EXPECT_EQ(back.scenario, j.scenario);
    EXPECT_EQ(back.config, j.config);
    EXPECT_EQ(back.cooperation_weight, j.cooperation_weight);
    EXPECT_EQ(back.repetition, j.repetition);
  }
  ExperimentJob job;
  std::string error;
  for (const char* bad : {"",
                          "table",
                          "table/exp03/directed/w0",
                          "table/exp03/directed/x0/r0",
                          "table/exp03/directed/w0/r-1",
                          // Beyond an int (used to wrap around).
                          "table/exp03/directed/w0/r4294967296",
                          "table/exp03/directed/wq/r0",
                          "/exp03/directed/w0/r0"}) {
    EXPECT_FALSE(ParseJobKey(bad, &job, &error)) << bad;
  }
}

TEST(ExperimentJobs, ParseShard) {
  int i = -1, n = -1;
  std::string error;
  EXPECT_TRUE(ParseShard("2/5", &i, &n, &error));
  EXPECT_EQ(i, 2);
  EXPECT_EQ(n, 5);
  for (const char* bad : {"5/5", "-1/3", "1/0", "a/3", "3", "1/2x", "/2"}) {
    EXPECT_FALSE(ParseShard(bad, &i, &n, &error)) << bad;
    EXPECT_THAT(error, HasSubstr("shard")) << bad;
  }
}

ResultRow Row(const std::string& scenario,
              const std::string& config,
              int repetition,
              const std::string& status,
              int steps,
              double me_r,
              double me_t) {
  ResultRow r;
  r.job = {"table", scenario, config, 0.0, repetition};
  r.experiment = ExperimentNumber(scenario);
  r.sim_seed = 10 + repetition;
  r.status = status;
  r.success = status == "reached_goal";
  r.steps = steps;
  r.me_r_deg = me_r;
  r.me_t = me_t;
  r.ate = 0.01;
  r.min_object_clearance = 0.5;
  r.min_static_clearance = std::numeric_limits<double>::infinity();
  r.path_length = 10.0;
  r.wall_seconds = 1.0 + repetition;
  return r;
}

TEST(ResultsCsv, RoundTripKeepsEveryField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<ResultRow> rows = {
      Row("exp01_static_boxes", "directed", 0, "reached_goal", 233, nan, nan),
      Row("exp03_head_on",
          "undirected",
          1,
          "object_collision",
          32,
          5.125,
          0.0512345678)};
  rows[1].job.group = "cooperation";
  rows[1].job.config = "cooperative";
  rows[1].job.cooperation_weight = 0.23;
  std::string text = ResultsCsvHeader();
  for (const auto& r : rows) text += ResultRowCsv(r);
  const std::vector<ResultRow> back = ParseResultsCsv(text, "r.csv");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[1].job.Key(), rows[1].job.Key());
  EXPECT_EQ(back[1].status, "object_collision");
  EXPECT_FALSE(back[1].success);
  EXPECT_EQ(back[1].steps, 32);
  EXPECT_DOUBLE_EQ(back[1].me_t, 0.0512345678);
  EXPECT_TRUE(std::isnan(back[0].me_r_deg));
  EXPECT_TRUE(std::isinf(back[0].min_static_clearance));
  EXPECT_EQ(back[0].sim_seed, 10u);
}

TEST(ResultsCsv, ErrorsNameFileLineAndColumn) {
  const auto message = [](const std::string& text) {
    try {
      ParseResultsCsv(text, "r.csv");
    } catch (const ParseError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string good = ResultRowCsv(
      Row("exp03_head_on", "directed", 0, "reached_goal", 90, 1, 0.01));
  EXPECT_THAT(message("a,b\n"),
              HasSubstr("r.csv:1: expected the results header"));
  EXPECT_THAT(message(ResultsCsvHeader() + "table,3,exp03\n"),
              HasSubstr("r.csv:2: expected 20 fields, found 3"));
  std::string bad = good;
  bad.replace(bad.find(",90,"), 4, ",9x,");
  EXPECT_THAT(message(ResultsCsvHeader() + bad),
              HasSubstr("r.csv:2: column steps: '9x'"));
  EXPECT_THAT(message(""), HasSubstr("empty"));
  // sim_seed is an unsigned 32-bit seed: -1 used to wrap around to
  // 4294967295.
  bad = good;
  bad.replace(bad.find(",10,"), 4, ",-1,");
  EXPECT_THAT(message(ResultsCsvHeader() + bad),
              HasSubstr("r.csv:2: column sim_seed: '-1' is outside [0, "
                        "4294967295]"));
  bad = good;
  bad.replace(bad.find(",10,"), 4, ",4294967296,");
  EXPECT_THAT(message(ResultsCsvHeader() + bad),
              HasSubstr("column sim_seed: '4294967296' is outside"));
  bad = good;
  bad.replace(bad.find(",10,"), 4, ",4294967295,");
  EXPECT_EQ(message(ResultsCsvHeader() + bad), "no error");
  bad = good;
  bad.replace(bad.find(",0,10,"), 6, ",-1,10,");
  EXPECT_THAT(message(ResultsCsvHeader() + bad),
              HasSubstr("column repetition: '-1' is outside [0, 2147483647]"));
}

TEST(ResultsCsv, MergeShardsDedupesAndDetectsConflicts) {
  const ResultRow a =
      Row("exp03_head_on", "directed", 0, "reached_goal", 90, 0.4, 0.01);
  const ResultRow b =
      Row("exp03_head_on", "directed", 1, "reached_goal", 94, 0.6, 0.02);
  ResultRow a_again = a;
  a_again.wall_seconds = 99.0;  // timing may differ
  const std::vector<ResultRow> merged = MergeResults({{b, a}, {a_again}});
  ASSERT_EQ(merged.size(), 2u);
  EXPECT_EQ(merged[0].job.repetition, 0);
  EXPECT_EQ(merged[1].job.repetition, 1);
  ResultRow conflict = a;
  conflict.steps = 91;
  try {
    MergeResults({{a}, {conflict}});
    FAIL() << "a conflict must be reported";
  } catch (const ParseError& e) {
    EXPECT_THAT(e.what(), HasSubstr("table/exp03_head_on/directed/w0/r0"));
  }
}

TEST(Aggregate, MeanAndSampleStandardDeviation) {
  const MeanSpread m = ComputeMeanSpread(
      {1.0, 2.0, 3.0, 4.0, std::numeric_limits<double>::quiet_NaN()});
  EXPECT_EQ(m.n, 4);
  EXPECT_DOUBLE_EQ(m.mean, 2.5);
  EXPECT_NEAR(m.spread, std::sqrt(5.0 / 3.0), 1e-12);
  EXPECT_EQ(ComputeMeanSpread({7.0}).spread, 0.0);
  EXPECT_EQ(ComputeMeanSpread({}).n, 0);
}

TEST(TableII, MarkdownFromKnownRows) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<ResultRow> rows = {
      Row("exp01_static_boxes",
          "undirected",
          0,
          "static_collision",
          180,
          nan,
          nan),
      Row("exp01_static_boxes", "directed", 0, "reached_goal", 233, nan, nan),
      Row("exp03_head_on", "undirected", 0, "object_collision", 32, 5.0, 0.05),
      Row("exp03_head_on", "directed", 0, "reached_goal", 90, 0.3, 0.01),
      Row("exp03_head_on", "directed", 1, "reached_goal", 94, 0.5, 0.02),
  };
  const std::string md = TableIIMarkdown(rows, {"undirected", "directed"});
  EXPECT_THAT(md, HasSubstr("| | config | 1 (S) | 3 (D) |"));
  EXPECT_THAT(md, HasSubstr("| ME_r (deg) | undirected | n/a | 5.00 |"));
  EXPECT_THAT(md, HasSubstr("| ME_r (deg) | directed | n/a | 0.40 ± 0.14 |"));
  EXPECT_THAT(md, HasSubstr("| ME_t (m) | directed | n/a | 0.015 ± 0.007 |"));
  EXPECT_THAT(md, HasSubstr("| Success | undirected | 0/1 | 0/1 |"));
  EXPECT_THAT(md, HasSubstr("| Success | directed | 1/1 | 2/2 |"));
  EXPECT_THAT(md, HasSubstr("| Steps | undirected | 180 (c) | 32 (c) |"));
  EXPECT_THAT(md, HasSubstr("| Steps | directed | 233 | 92.0 ± 2.8 |"));
}

TEST(Cooperation, MarkdownFromKnownRows) {
  std::vector<ResultRow> rows;
  for (int r = 0; r < 2; ++r) {
    ResultRow b = Row(
        "exp03_reactive", "directed", r, "reached_goal", 92 + 4 * r, 0.3, 0.01);
    b.job.group = "cooperation";
    rows.push_back(b);
  }
  ResultRow c =
      Row("exp03_reactive", "cooperative", 0, "reached_goal", 82, 0.3, 0.01);
  c.job.group = "cooperation";
  c.job.cooperation_weight = 0.05;
  rows.push_back(c);
  const std::string md = CooperationMarkdown(rows);
  EXPECT_THAT(md, HasSubstr("| C-DynoJEPP | 0.05 | 1 | 1/1 | 82 |"));
  EXPECT_THAT(md,
              HasSubstr("| DynoJEPP (directed) | - | 2 | 2/2 | 94.0 ± 2.8 |"));
  EXPECT_THAT(md, HasSubstr("C-DynoJEPP: fastest successful run 82 steps"));
  EXPECT_THAT(
      md,
      HasSubstr(
          "DynoJEPP (directed): fastest successful run 92 steps, mean 94.0"));
}

}  // namespace
}  // namespace dynojepp

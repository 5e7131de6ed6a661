#include "dynojepp/eval/run_scenario.h"

#include <cstdio>
#include <filesystem>
#include <string>

#include "dynojepp/eval/experiment_runner.h"
#include "dynojepp/eval/run_outputs.h"
#include "dynojepp/io/measurement_dataset.h"
#include "dynojepp/io/tum_writer.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "short_scenario.h"

namespace dynojepp {
namespace {

using ::testing::HasSubstr;

TEST(RunScenario, ResolvesNamesAndReportsBadInput) {
  const std::string dir = std::string(DYNOJEPP_SOURCE_DIR) + "/data/scenarios";
  EXPECT_EQ(ResolveScenarioPath("exp03_head_on", dir),
            dir + "/exp03_head_on.yaml");
  EXPECT_EQ(ResolveScenarioPath("exp03_head_on.yaml", dir),
            dir + "/exp03_head_on.yaml");
  EXPECT_EQ(ResolveScenarioPath("no_such_scenario", dir), "");
  RunSpec spec;
  spec.scenario = "no_such_scenario";
  spec.scenario_dir = dir;
  RunOutput out;
  std::string error;
  EXPECT_FALSE(RunScenario(spec, &out, &error));
  EXPECT_THAT(error, HasSubstr("no_such_scenario"));
  spec.scenario = ShortScenario("exp03_head_on", 5, "exp03_short");
  spec.config = "no_such_config";
  EXPECT_FALSE(RunScenario(spec, &out, &error));
  EXPECT_THAT(error, HasSubstr("unknown controller 'no_such_config'"));
  spec.config = "route";
  spec.map_override = "/nonexistent/map.yaml";
  EXPECT_FALSE(RunScenario(spec, &out, &error));
  EXPECT_THAT(error, HasSubstr("/nonexistent/map.yaml"));
}

// The route controller with the estimator alongside, end to end: metrics
// are finite and the run is deterministic for a (scenario, config, seed);
// another repetition changes the noise. The object is first measured at
// about step 42.
TEST(RunScenario, RouteRunIsDeterministicAndWritesItsFiles) {
  RunSpec spec;
  spec.scenario = ShortScenario("exp03_head_on", 55, "exp03_short");
  spec.config = "route";
  RunOutput a, b, c;
  std::string error;
  ASSERT_TRUE(RunScenario(spec, &a, &error)) << error;
  ASSERT_TRUE(RunScenario(spec, &b, &error)) << error;
  spec.scenario = ShortScenario("exp03_head_on", 10, "exp03_shorter");
  spec.repetition = 1;
  ASSERT_TRUE(RunScenario(spec, &c, &error)) << error;
  EXPECT_EQ(a.summary.status, "timeout");
  EXPECT_EQ(a.summary.steps, 55);
  EXPECT_EQ(a.summary.seed + 1, c.summary.seed);
  EXPECT_GT(a.summary.me_steps, 0);
  EXPECT_TRUE(std::isfinite(a.summary.me_t));
  EXPECT_LT(a.summary.ate, 0.2);
  // Bit for bit, also within one process (no order depends on the heap;
  // test/eval/reproducibility_test.cc perturbs it on purpose).
  EXPECT_EQ(a.summary.me_t, b.summary.me_t);
  EXPECT_EQ(a.summary.ate, b.summary.ate);
  EXPECT_EQ(a.record.steps.size(), b.record.steps.size());
  for (size_t k = 0; k < a.record.steps.size(); ++k) {
    ASSERT_TRUE(a.record.steps[k].T_world_body_est.has_value());
    EXPECT_EQ(a.record.steps[k].T_world_body_est->translation(),
              b.record.steps[k].T_world_body_est->translation());
  }
  // Repetition 1 has other noise: its first ten estimates differ.
  EXPECT_GT((a.record.steps[9].T_world_body_est->translation() -
             c.record.steps[9].T_world_body_est->translation())
                .norm(),
            1e-6);

  const std::string dir = ::testing::TempDir() + "/run_scenario_test/out";
  RunOutputPaths paths{
      dir + "/s.json", dir + "/f.png", dir + "/steps.csv", dir + "/tum"};
  std::vector<std::string> written;
  ASSERT_TRUE(WriteRunOutputs(
      a, paths, FigureOptionsFor(a.summary, 800), &written, &error))
      << error;
  EXPECT_GE(written.size(), 3u + 4u);  // ego est/gt, object est/gt
  for (const std::string& p : written)
    EXPECT_TRUE(std::filesystem::exists(p)) << p;
  const auto ego = ReadTumFile(dir + "/tum/ego_ground_truth.tum");
  EXPECT_EQ(ego.size(), a.record.ground_truth.size());
  EXPECT_NO_THROW(ReadTumFile(dir + "/tum/object_1_estimate.tum"));
  std::filesystem::remove_all(dir);
}

// The DynoJEPP configurations report their plan, global path, local goal
// and estimates through the telemetry.
TEST(RunScenario, DynoJeppTelemetryIsFilled) {
  RunSpec spec;
  spec.scenario = ShortScenario("exp03_head_on", 6, "exp03_six");
  spec.config = "directed";
  int steps = 0;
  spec.record.on_step = [&](const RunRecord&, const sim::StepTelemetry& t) {
    ++steps;
    EXPECT_TRUE(t.T_world_body.has_value());
    EXPECT_EQ(t.ego_plan.size(), 30u);
    EXPECT_GE(t.global_path.size(), 2u);
    EXPECT_TRUE(t.local_goal.has_value());
    EXPECT_EQ(t.status, "ok");
    EXPECT_FALSE(t.ego_trajectory.empty());
  };
  RunOutput out;
  std::string error;
  ASSERT_TRUE(RunScenario(spec, &out, &error)) << error;
  EXPECT_EQ(steps, 6);
  EXPECT_EQ(out.summary.config, "directed");
  EXPECT_LT(out.summary.ate, 0.1);
}

TEST(ExperimentRunner, RowsAndCsvOfTwoJobs) {
  const std::string scenario =
      ShortScenario("exp03_head_on", 10, "exp03_short");
  ExperimentRunnerOptions options;
  options.scenario_dir = "";
  options.csv_path = ::testing::TempDir() + "/run_scenario_test/rows.csv";
  int callbacks = 0;
  options.on_result = [&](int i, int n, const ResultRow&) {
    EXPECT_EQ(i, callbacks++);
    EXPECT_EQ(n, 2);
  };
  std::vector<ResultRow> rows;
  std::string error;
  ASSERT_TRUE(RunExperimentJobs({{"table", scenario, "route", 0.0, 0},
                                 {"table", scenario, "route", 0.0, 1}},
                                options,
                                &rows,
                                &error))
      << error;
  ASSERT_EQ(rows.size(), 2u);
  const std::vector<ResultRow> back = ReadResultsCsv(options.csv_path);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[1].job.repetition, 1);
  EXPECT_EQ(back[0].steps, 10);
  EXPECT_TRUE(std::isnan(back[0].me_t));  // the object is not seen yet
  EXPECT_NEAR(back[0].ate, rows[0].ate, 1e-9 * rows[0].ate);  // %.9g
  std::vector<ResultRow> bad;
  EXPECT_FALSE(RunExperimentJobs(
      {{"table", scenario, "nope", 0.0, 0}}, options, &bad, &error));
  EXPECT_THAT(error, HasSubstr("table/"));
}

// dynojepp_sim --record: the run is saved as a measurement dataset with one
// frame per step whose ground truth is the run's (to the writer's 17 digits).
TEST(RunScenario, RecordDirSavesTheRunAsADataset) {
  RunSpec spec;
  spec.scenario = ShortScenario("exp03_head_on", 12, "exp03_recorded");
  spec.config = "route";
  spec.record_dir = std::string(DYNOJEPP_BINARY_DIR) + "/test/recorded_run";
  std::filesystem::remove_all(spec.record_dir);
  RunOutput out;
  std::string error;
  ASSERT_TRUE(RunScenario(spec, &out, &error)) << error;
  const MeasurementDataset d = ReadMeasurementDataset(spec.record_dir);
  ASSERT_EQ(d.frames.size(), out.record.steps.size());
  ASSERT_TRUE(d.has_ground_truth);
  for (size_t k = 0; k < d.frames.size(); ++k) {
    ASSERT_TRUE(d.frames[k].T_world_body.has_value());
    const Eigen::Vector3d t = d.frames[k].T_world_body->translation();
    EXPECT_NEAR(t.x(), out.record.steps[k].gt_ego.x, 1e-12) << k;
    EXPECT_NEAR(t.y(), out.record.steps[k].gt_ego.y, 1e-12) << k;
  }
  EXPECT_FALSE(d.frames.back().points.empty());
  // An unwritable directory is an error, not a crash.
  spec.record_dir = "/proc/dynojepp_cannot_write_here";
  EXPECT_FALSE(RunScenario(spec, &out, &error));
  EXPECT_FALSE(error.empty());
}

}  // namespace
}  // namespace dynojepp

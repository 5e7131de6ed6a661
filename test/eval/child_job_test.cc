// ChildJob (eval/child_job.h), the child-process runner of the experiment
// runner and the sweep, with /bin/sh as the child: it gets
// `--job=<key> --job_csv=<file>` as $1 and $2.
#include "dynojepp/eval/child_job.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

using State = ChildJob::State;

// sh -c <script> sh --job=<key> --job_csv=<file>
std::vector<std::string> Script(const std::string& script) {
  return {"-c", script, "sh"};
}

std::string Contents(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(ChildJob, PassesTheKeyAndTheFileAndRemovesTheFile) {
  std::string csv;
  {
    ChildJob child;
    ASSERT_EQ(child.Start("/bin/sh",
                          Script("echo \"$1\" > \"${2#--job_csv=}\""),
                          "directed|7|/m",
                          "/tmp/dynojepp_child_test_XXXXXX"),
              State::kRunning);
    csv = child.csv_path();
    EXPECT_THAT(csv, ::testing::StartsWith("/tmp/dynojepp_child_test_"));
    EXPECT_EQ(child.Wait(/*block=*/true), State::kExited);
    EXPECT_TRUE(child.succeeded());
    EXPECT_EQ(Contents(csv), "--job=directed|7|/m\n");
    // Moving keeps the file with the new owner.
    ChildJob moved = std::move(child);
    EXPECT_EQ(moved.csv_path(), csv);
    EXPECT_TRUE(child.csv_path().empty());
    EXPECT_TRUE(std::filesystem::exists(csv));
  }
  EXPECT_FALSE(std::filesystem::exists(csv));
}

TEST(ChildJob, ReportsFailures) {
  ChildJob exit3;
  ASSERT_EQ(exit3.Start("/bin/sh", Script("exit 3"), "k", "/tmp/cj_XXXXXX"),
            State::kRunning);
  EXPECT_EQ(exit3.Wait(true), State::kExited);
  EXPECT_FALSE(exit3.succeeded());
  EXPECT_EQ(exit3.FailureText(), "exit status 3");

  ChildJob signalled;
  ASSERT_EQ(
      signalled.Start("/bin/sh", Script("kill -9 $$"), "k", "/tmp/cj_XXXXXX"),
      State::kRunning);
  EXPECT_EQ(signalled.Wait(true), State::kExited);
  EXPECT_FALSE(signalled.succeeded());
  EXPECT_EQ(signalled.FailureText(), "killed by signal 9");

  ChildJob missing;
  EXPECT_EQ(missing.Start("/nonexistent/exe", {}, "k", "/tmp/cj_XXXXXX"),
            State::kSpawnFailed);
  EXPECT_TRUE(missing.csv_path().empty());

  ChildJob no_dir;
  EXPECT_EQ(no_dir.Start("/bin/sh", {}, "k", "/nonexistent/cj_XXXXXX"),
            State::kNoTempFile);
}

// Polling (block false) sees a running child; past the wall-time limit it
// is killed. (exec: the kill must hit the sleeping process itself, else an
// orphaned sleep keeps ctest's output pipe open for 30 s.)
TEST(ChildJob, KillsAChildOverTheTimeLimit) {
  ChildJob child;
  ASSERT_EQ(
      child.Start("/bin/sh", Script("exec sleep 30"), "k", "/tmp/cj_XXXXXX"),
      State::kRunning);
  EXPECT_EQ(child.Wait(/*block=*/false, /*timeout_seconds=*/60.0),
            State::kRunning);
  State s = State::kRunning;
  for (int i = 0; i < 2000 && s == State::kRunning; ++i) {
    s = child.Wait(/*block=*/false, /*timeout_seconds=*/0.05);
    if (s == State::kRunning) usleep(10000);
  }
  EXPECT_EQ(s, State::kKilled);
  EXPECT_FALSE(child.succeeded());
  EXPECT_LT(child.elapsed_seconds(), 20.0);
}

}  // namespace
}  // namespace dynojepp

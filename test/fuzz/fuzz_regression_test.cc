// Replays every seed (test/fuzz/corpus/<target>/) and every input that once
// crashed or hung a fuzz target (test/fuzz/regressions/<target>/) through
// the parser: each must return cleanly, accepted or rejected with
// ParseError. Seeds named ok_* must be accepted (so that the fuzzers start
// from inputs that reach deep into the parsers); regressions named
// reject_* must be rejected, accept_* accepted. Always built; under
// scripts/sanitize.sh it also checks them under ASan + UBSan.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <vector>

#include "fuzz_targets.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace fuzz {
namespace {

namespace fs = std::filesystem;

const fs::path kFuzzDir = fs::path(DYNOJEPP_SOURCE_DIR) / "test" / "fuzz";

std::vector<fs::path> FilesIn(const fs::path& dir) {
  std::vector<fs::path> files;
  if (!fs::is_directory(dir)) return files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.is_regular_file()) files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in),
                     std::istreambuf_iterator<char>());
}

bool RunTarget(const Target& target, const std::string& bytes) {
  return target.run(reinterpret_cast<const std::uint8_t*>(bytes.data()),
                    bytes.size());
}

bool StartsWith(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

class FuzzReplayTest : public ::testing::TestWithParam<std::string> {};

TEST_P(FuzzReplayTest, SeedsAndRegressionsReturnCleanly) {
  const Target* target = FindTarget(GetParam());
  ASSERT_NE(target, nullptr);
  const std::vector<fs::path> seeds = FilesIn(kFuzzDir / "corpus" / GetParam());
  ASSERT_FALSE(seeds.empty()) << "no seeds in corpus/" << GetParam();
  int accepted_seeds = 0;
  for (const fs::path& file : seeds) {
    SCOPED_TRACE(file.string());
    bool accepted = false;
    EXPECT_NO_THROW(accepted = RunTarget(*target, ReadBytes(file)));
    if (StartsWith(file.filename().string(), "ok_")) {
      EXPECT_TRUE(accepted) << "seed " << file << " must parse";
    }
    accepted_seeds += accepted ? 1 : 0;
  }
  EXPECT_GT(accepted_seeds, 0) << "no seed of " << GetParam() << " parses";
  for (const fs::path& file : FilesIn(kFuzzDir / "regressions" / GetParam())) {
    SCOPED_TRACE(file.string());
    bool accepted = true;
    EXPECT_NO_THROW(accepted = RunTarget(*target, ReadBytes(file)));
    if (StartsWith(file.filename().string(), "reject_")) {
      EXPECT_FALSE(accepted) << file << " must be rejected";
    }
    if (StartsWith(file.filename().string(), "accept_")) {
      EXPECT_TRUE(accepted) << file << " must be accepted";
    }
  }
}

std::vector<std::string> TargetNames() {
  std::vector<std::string> names;
  for (const Target& t : Targets()) names.push_back(t.name);
  return names;
}

INSTANTIATE_TEST_SUITE_P(AllParsers,
                         FuzzReplayTest,
                         ::testing::ValuesIn(TargetNames()),
                         [](const auto& info) { return info.param; });

// Every corpus and regression folder belongs to a target (a typo in a folder
// name would silently skip its files).
TEST(FuzzReplay, EveryFolderNamesATarget) {
  for (const char* kind : {"corpus", "regressions"}) {
    const fs::path dir = kFuzzDir / kind;
    if (!fs::is_directory(dir)) continue;
    for (const auto& entry : fs::directory_iterator(dir)) {
      EXPECT_NE(FindTarget(entry.path().filename().string()), nullptr)
          << entry.path();
    }
  }
}

TEST(FuzzReplay, SplitSegmentsKeepsEachFilesLastNewline) {
  const std::string text = "a: 1\n%%\nb\n%%\n\n%%\n";
  const auto segments = SplitSegments(
      reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
  EXPECT_THAT(segments, ::testing::ElementsAre("a: 1\n", "b\n", "\n", ""));
}

}  // namespace
}  // namespace fuzz
}  // namespace dynojepp

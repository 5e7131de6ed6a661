// Test helper shared by the eval tests that run short closed loops.
#ifndef DYNOJEPP_TEST_EVAL_SHORT_SCENARIO_H_
#define DYNOJEPP_TEST_EVAL_SHORT_SCENARIO_H_

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "gtest/gtest.h"

namespace dynojepp {

// data/scenarios/<scenario>.yaml cut to `steps` steps, with its map path made
// absolute, written as <file_name>.yaml to a scratch directory of the calling
// test; returns the path. One directory per test: ctest runs the tests of a
// file in parallel processes, and a shared file would be rewritten under a
// running test.
inline std::string ShortScenario(const std::string& scenario,
                                 int steps,
                                 const std::string& file_name) {
  const std::string source = DYNOJEPP_SOURCE_DIR;
  std::ifstream in(source + "/data/scenarios/" + scenario + ".yaml");
  std::stringstream buffer;
  buffer << in.rdbuf();
  std::string text = buffer.str();
  text = std::regex_replace(text,
                            std::regex("max_steps: [0-9]+"),
                            "max_steps: " + std::to_string(steps));
  text = std::regex_replace(text,
                            std::regex("map: \\.\\./maps/warehouse.yaml"),
                            "map: " + source + "/data/maps/warehouse.yaml");
  const ::testing::TestInfo* test =
      ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string dir =
      ::testing::TempDir() + "/" + test->test_suite_name() + "/" + test->name();
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/" + file_name + ".yaml";
  std::ofstream(path) << text;
  return path;
}

}  // namespace dynojepp

#endif  // DYNOJEPP_TEST_EVAL_SHORT_SCENARIO_H_

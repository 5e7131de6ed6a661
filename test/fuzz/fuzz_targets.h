// Fuzz entry points, one per parser of a file the project reads. Each takes
// raw bytes, feeds them to the parser (writing them to scratch files where
// the parser reads a file or a directory) and returns normally both when the
// input is accepted and when the parser rejects it with ParseError. Anything
// else -- another exception, a crash, a sanitizer report, a hang -- is a bug.
// They return true if the parser accepted the input.
//
// The same functions back the libFuzzer binaries (test/fuzz/CMakeLists.txt,
// DYNOJEPP_FUZZ=ON, scripts/fuzz.sh) and the always-built regression test
// (fuzz_regression_test.cc), which replays test/fuzz/corpus/<target>/ and
// test/fuzz/regressions/<target>/.
//
// Multi-file inputs (datasets) are one byte string split at "\n%%\n": the
// '\n' ends segment i, which becomes file i of the target's list
// (Target::files); a file with no segment is not written, an empty file is
// written as a blank line.
#ifndef DYNOJEPP_TEST_FUZZ_FUZZ_TARGETS_H_
#define DYNOJEPP_TEST_FUZZ_FUZZ_TARGETS_H_

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace dynojepp {
namespace fuzz {

using TargetFunction = bool (*)(const std::uint8_t* data, std::size_t size);

struct Target {
  const char* name;  // fuzz_<name> binary, corpus/<name>, regressions/<name>
  TargetFunction run;
  std::vector<std::string> files;  // multi-file targets: the file of segment i
};

// key_value, scenario, map_yaml, map_image, measurement_dataset,
// vdo_dataset, tum, results_csv.
const std::vector<Target>& Targets();
const Target* FindTarget(const std::string& name);

// Splits at "\n%%\n" (see above).
std::vector<std::string> SplitSegments(const std::uint8_t* data,
                                       std::size_t size);

bool FuzzKeyValue(const std::uint8_t* data, std::size_t size);
bool FuzzScenario(const std::uint8_t* data, std::size_t size);
bool FuzzMapYaml(const std::uint8_t* data, std::size_t size);
bool FuzzMapImage(const std::uint8_t* data, std::size_t size);
bool FuzzMeasurementDataset(const std::uint8_t* data, std::size_t size);
bool FuzzVdoDataset(const std::uint8_t* data, std::size_t size);
bool FuzzTum(const std::uint8_t* data, std::size_t size);
bool FuzzResultsCsv(const std::uint8_t* data, std::size_t size);

}  // namespace fuzz
}  // namespace dynojepp

#endif  // DYNOJEPP_TEST_FUZZ_FUZZ_TARGETS_H_

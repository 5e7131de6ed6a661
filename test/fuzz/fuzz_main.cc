// The libFuzzer entry point of one target; DYNOJEPP_FUZZ_FUNCTION names it
// (test/fuzz/CMakeLists.txt builds one binary per fuzz_targets.h function).
#include <cstddef>
#include <cstdint>

#include "fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,
                                      std::size_t size) {
  dynojepp::fuzz::DYNOJEPP_FUZZ_FUNCTION(data, size);
  return 0;
}

# Helpers shared by the library, the apps and the tests.

# Warnings used on every target of the project (not exported to consumers).
function(dynojepp_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wno-unused-parameter)
endfunction()

set(DYNOJEPP_TEST_TIMEOUT 1200 CACHE STRING "ctest timeout of each gtest (s)")
set(DYNOJEPP_TEST_DISCOVERY_TIMEOUT 60 CACHE STRING
    "timeout of listing a test executable's tests (s)")

# dynojepp_add_test(NAME name SOURCES a_test.cc b_test.cc [LIBS ...])
# One GoogleTest executable; its tests are discovered at ctest time so that a
# build never runs test binaries.
function(dynojepp_add_test)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;LIBS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE dynojepp::dynojepp GTest::gmock
                                            GTest::gtest_main ${ARG_LIBS})
  target_compile_definitions(
    ${ARG_NAME} PRIVATE DYNOJEPP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                        DYNOJEPP_BINARY_DIR="${PROJECT_BINARY_DIR}")
  set_target_properties(${ARG_NAME} PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                                               ${PROJECT_BINARY_DIR}/test)
  dynojepp_set_warnings(${ARG_NAME})
  # A hang becomes a failure, not a stuck CI job (the slowest test takes
  # ~4 min on a loaded 2-core machine). The sanitizer build raises it
  # (scripts/sanitize.sh: -DDYNOJEPP_TEST_TIMEOUT=...).
  gtest_discover_tests(${ARG_NAME} DISCOVERY_MODE PRE_TEST
                       DISCOVERY_TIMEOUT ${DYNOJEPP_TEST_DISCOVERY_TIMEOUT}
                       WORKING_DIRECTORY ${PROJECT_BINARY_DIR}
                       PROPERTIES TIMEOUT ${DYNOJEPP_TEST_TIMEOUT})
endfunction()

# dynojepp_add_app(name source.cc [LIBS ...]): a thin command-line tool in bin/.
function(dynojepp_add_app name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE dynojepp::dynojepp gflags ${ARG_LIBS})
  dynojepp_set_warnings(${name})
endfunction()

# libFuzzer targets (DYNOJEPP_FUZZ=ON, clang only; scripts/fuzz.sh). Only the
# parser sources are compiled, instrumented with
# -fsanitize=fuzzer-no-link,address,undefined, into dynojepp_fuzz_parsers;
# the rest of the library is not built. One binary fuzz_<name> per target
# of fuzz_targets.h.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "DYNOJEPP_FUZZ=ON needs clang (libFuzzer): configure "
                      "with -DCMAKE_CXX_COMPILER=clang++")
endif()

set(src ${PROJECT_SOURCE_DIR}/dynojepp)
add_library(dynojepp_fuzz_parsers STATIC
  ${src}/io/key_value_file.cc
  ${src}/io/measurement_dataset.cc
  ${src}/io/vdo_dataset.cc
  ${src}/io/tum_writer.cc
  ${src}/io/json_writer.cc
  ${src}/map/map_io.cc
  ${src}/sim/scenario.cc
  ${src}/sim/collision.cc
  ${src}/sim/camera.cc
  ${src}/eval/experiment_table.cc
  ${src}/eval/run_summary.cc
  ${src}/eval/run_record.cc
  ${src}/eval/metrics.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_targets.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/link_stubs.cc)
target_include_directories(dynojepp_fuzz_parsers PUBLIC ${PROJECT_SOURCE_DIR}
                                                        ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dynojepp_fuzz_parsers PUBLIC Ceres::ceres Eigen3::Eigen
                      opencv_core opencv_imgproc opencv_imgcodecs)
target_compile_definitions(dynojepp_fuzz_parsers
                           PRIVATE DYNOJEPP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(dynojepp_fuzz_parsers PUBLIC -g -O1
                       -fno-omit-frame-pointer
                       -fsanitize=fuzzer-no-link,address,undefined
                       -fno-sanitize-recover=undefined)
dynojepp_set_warnings(dynojepp_fuzz_parsers)

set(DYNOJEPP_FUZZ_TARGETS
    key_value:FuzzKeyValue scenario:FuzzScenario map_yaml:FuzzMapYaml
    map_image:FuzzMapImage measurement_dataset:FuzzMeasurementDataset
    vdo_dataset:FuzzVdoDataset tum:FuzzTum results_csv:FuzzResultsCsv)
foreach(pair ${DYNOJEPP_FUZZ_TARGETS})
  string(REPLACE ":" ";" parts ${pair})
  list(GET parts 0 name)
  list(GET parts 1 function)
  add_executable(fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_main.cc)
  target_compile_definitions(fuzz_${name}
                             PRIVATE DYNOJEPP_FUZZ_FUNCTION=${function})
  target_link_libraries(fuzz_${name} PRIVATE dynojepp_fuzz_parsers)
  target_link_options(fuzz_${name} PRIVATE
                      -fsanitize=fuzzer,address,undefined)
  set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                                                ${PROJECT_BINARY_DIR}/fuzz)
endforeach()

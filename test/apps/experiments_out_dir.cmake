# dynojepp_experiments with --out_dir elsewhere, run from a scratch working
# directory: its results land in --out_dir and nothing is created where it
# ran. Its isolated children (one process per run) used to create their
# default out/experiments there, empty.
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR}/cwd)
execute_process(
  COMMAND ${EXPERIMENTS} --only table --configs directed
          --scenarios exp03_head_on --seeds 1 --out_dir ${WORK_DIR}/out
  WORKING_DIRECTORY ${WORK_DIR}/cwd
  RESULT_VARIABLE rc
  OUTPUT_VARIABLE out
  ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "dynojepp_experiments failed (${rc}):\n${out}\n${err}")
endif()
foreach(f results.csv tables.md)
  if(NOT EXISTS ${WORK_DIR}/out/${f})
    message(FATAL_ERROR "no ${WORK_DIR}/out/${f}")
  endif()
endforeach()
file(GLOB_RECURSE left LIST_DIRECTORIES true ${WORK_DIR}/cwd/*)
if(left)
  message(FATAL_ERROR "left in the working directory: ${left}")
endif()

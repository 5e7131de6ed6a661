include(GoogleTest)

# One test executable per library module: test/<module>/*_test.cc ->
# dynojepp_<module>_test. Tests mirror dynojepp/<module>/.
file(GLOB DYNOJEPP_TEST_MODULES LIST_DIRECTORIES true CONFIGURE_DEPENDS
     RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(module ${DYNOJEPP_TEST_MODULES})
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${module})
    file(GLOB module_tests CONFIGURE_DEPENDS
         ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cc)
    if(module_tests)
      dynojepp_add_test(NAME dynojepp_${module}_test SOURCES ${module_tests})
    endif()
  endif()
endforeach()

# The installed package: install this build to a scratch prefix, then
# configure, build and run test/package_consumer against it.
add_test(NAME package_consumer
         COMMAND ${CMAKE_COMMAND}
                 -DBUILD_DIR=${PROJECT_BINARY_DIR}
                 -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/package_consumer
                 -DWORK_DIR=${PROJECT_BINARY_DIR}/package_consumer_work
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/package_consumer/run_consumer.cmake)
set_tests_properties(package_consumer PROPERTIES TIMEOUT 600)

# An app's outputs go where its flags say (test/apps).
if(TARGET dynojepp_experiments)
  add_test(NAME experiments_out_dir
           COMMAND ${CMAKE_COMMAND}
                   -DEXPERIMENTS=$<TARGET_FILE:dynojepp_experiments>
                   -DWORK_DIR=${PROJECT_BINARY_DIR}/experiments_out_dir_work
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/apps/experiments_out_dir.cmake)
  set_tests_properties(experiments_out_dir PROPERTIES TIMEOUT 300)
endif()

# The fuzz targets' entry points also back the always-built replay test of
# their seeds and regression inputs (test/fuzz/fuzz_regression_test.cc).
if(TARGET dynojepp_fuzz_test)
  target_sources(dynojepp_fuzz_test PRIVATE fuzz/fuzz_targets.cc)
endif()

# The library: every module folder's .cc files. One concept a file; a new file
# in a module is picked up without editing this list.
file(GLOB DYNOJEPP_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/*/internal/*.cc)

add_library(dynojepp ${DYNOJEPP_SOURCES})
add_library(dynojepp::dynojepp ALIAS dynojepp)
target_include_directories(
  dynojepp PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(dynojepp PUBLIC cxx_std_17)
target_link_libraries(dynojepp PUBLIC Ceres::ceres Eigen3::Eigen
                                      opencv_core opencv_imgproc
                                      opencv_imgcodecs opencv_video)
set_target_properties(dynojepp PROPERTIES POSITION_INDEPENDENT_CODE ON)
dynojepp_set_warnings(dynojepp)

# A sanitized static library needs the sanitizer runtimes at every link,
# including a consumer's of the installed package (test/package_consumer).
if(DYNOJEPP_SANITIZE)
  target_link_options(dynojepp INTERFACE -fsanitize=address,undefined)
endif()

cmake_minimum_required(VERSION 3.18)
project(dynojepp VERSION 0.1.0 LANGUAGES CXX)

# Joint Dynamic SLAM, object motion prediction and factor-graph MPC in one
# Ceres problem, with directed factors (Kliniewski et al., DynoJEPP).

option(DYNOJEPP_BUILD_TESTS "Build the GoogleTest suite" ON)
option(DYNOJEPP_BUILD_APPS "Build the command-line applications" ON)
option(DYNOJEPP_BUILD_BENCHMARKS "Build the Google Benchmark targets" ON)
option(DYNOJEPP_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(DYNOJEPP_FUZZ "Build the libFuzzer targets of test/fuzz (clang)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(DynojeppHelpers)

if(DYNOJEPP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # Eigen picks its allocator by macro: under -fsanitize=address it stops
  # assuming glibc malloc is 16-byte aligned and switches to a hand-made
  # aligned malloc that stores an offset before the block. The Debian Ceres
  # (not sanitized) uses plain malloc/free for the same inline Eigen
  # templates, so memory allocated on one side and freed on the other was an
  # ASan "bad-free" (Eigen SVD inside Ceres). Force the unsanitized choice
  # (x86-64 glibc malloc is 16-byte aligned, EIGEN_MAX_ALIGN_BYTES 16 with
  # the default SSE2 flags both sides use).
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

find_package(Ceres 2.1 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs video)

add_subdirectory(dynojepp)

if(DYNOJEPP_BUILD_APPS)
  find_package(gflags REQUIRED)
  add_subdirectory(apps)
endif()

if(DYNOJEPP_FUZZ)
  add_subdirectory(test/fuzz)
endif()

if(DYNOJEPP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(test)
endif()

# ---- Installation and the CMake package -------------------------------------
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(DYNOJEPP_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/dynojepp)
install(TARGETS dynojepp
        EXPORT dynojeppTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY dynojepp/
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/dynojepp
        FILES_MATCHING PATTERN "*.h"
        PATTERN "internal" EXCLUDE)
install(EXPORT dynojeppTargets
        NAMESPACE dynojepp::
        DESTINATION ${DYNOJEPP_CMAKE_DIR})
configure_package_config_file(cmake/dynojeppConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/dynojeppConfig.cmake
                              INSTALL_DESTINATION ${DYNOJEPP_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/dynojeppConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/dynojeppConfig.cmake
              ${PROJECT_BINARY_DIR}/dynojeppConfigVersion.cmake
        DESTINATION ${DYNOJEPP_CMAKE_DIR})

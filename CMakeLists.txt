cmake_minimum_required(VERSION 3.18)
project(relalt VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Relative altitude, localization and velocity of a ground target from one camera")

if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  set(_relalt_top ON)
else()
  set(_relalt_top OFF)
endif()
option(RELALT_BUILD_TESTS "Build the GoogleTest suite" ${_relalt_top})
option(RELALT_BUILD_BENCH "Build the Google Benchmark micro-benchmarks" OFF)
option(RELALT_BUILD_PYTHON "Build the pybind11 module (used by pip install .)" OFF)
option(RELALT_NATIVE "Compile with -march=native (not portable)" OFF)
option(RELALT_BUILD_FUZZ "Build the libFuzzer harnesses in fuzz/ (Clang; the fuzz preset)" OFF)
option(RELALT_ESTIMATOR_ONLY
       "Only the estimator (relalt::estimator, relalt::estimator_full: Eigen, no OpenCV), e.g. for ARM" OFF)
option(RELALT_WERROR "Warnings are errors in the estimator and its tests (CI; PX4's rule)" OFF)
set(RELALT_SANITIZE "" CACHE STRING
    "Sanitizers for every target of this build, e.g. address,undefined (the asan preset)")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(RELALT_OPENCV_COMPONENTS core imgproc imgcodecs video)  # imgcodecs: the sim (JPEG)
set(RELALT_OVERLAY_OPENCV_COMPONENTS core imgproc imgcodecs videoio)  # relalt::overlay only
set(RELALT_MARKERS_OPENCV_COMPONENTS core imgproc aruco)  # relalt::markers only (contrib)
set(RELALT_APRILTAG_FOUND FALSE)  # src/ sets it when relalt::markers uses the AprilTag 3 library
# A missing dependency is one line that says what to install, not CMake's page on config files
# (the leading space keeps CMake from wrapping it).
find_package(Eigen3 3.3 QUIET NO_MODULE)
if(NOT Eigen3_FOUND)
  message(FATAL_ERROR " relalt needs Eigen 3.3+: apt-get install libeigen3-dev (or -DEigen3_DIR=<dir of Eigen3Config.cmake>)")
endif()
if(RELALT_ESTIMATOR_ONLY)
  foreach(opt RELALT_BUILD_BENCH RELALT_BUILD_PYTHON RELALT_BUILD_FUZZ)
    if(${opt})
      message(FATAL_ERROR " ${opt} needs OpenCV: it cannot be combined with RELALT_ESTIMATOR_ONLY")
    endif()
  endforeach()
else()
  find_package(OpenCV 4 QUIET COMPONENTS ${RELALT_OPENCV_COMPONENTS} videoio aruco)
endif()
if(NOT RELALT_ESTIMATOR_ONLY AND NOT OpenCV_FOUND)
  message(FATAL_ERROR " relalt needs OpenCV 4 with contrib's aruco: apt-get install libopencv-dev libopencv-contrib-dev (or -DOpenCV_DIR=<dir of OpenCVConfig.cmake>)")
endif()

configure_file(cmake/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/include/relalt/version.hpp @ONLY)

# Warnings for every target of ours (not for consumers).
add_library(relalt_warnings INTERFACE)
target_compile_options(relalt_warnings INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic>)

# PX4's rules for the estimator and its tests (docs/onboard.md): no exceptions, no RTTI, and the
# warnings PX4 builds with. relalt::estimator_full and the estimator tests use it privately.
# Also no FMA contraction: GCC fuses a·b + c where the ISA has FMA (aarch64 always, armv7 with
# VFPv4, x86 with -mfma), so the same source would round differently per target, and
# estimate_batch() would no longer equal estimate() bit for bit (seen on aarch64). A consumer
# that contracts gets results within a few ULPs (docs/onboard.md has the measured figures).
add_library(relalt_px4 INTERFACE)
target_compile_options(relalt_px4 INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-exceptions -fno-rtti -Wall -Wextra -Wdouble-promotion -Wshadow
                                 -ffp-contract=off>
  $<$<AND:$<BOOL:${RELALT_WERROR}>,$<CXX_COMPILER_ID:GNU,Clang>>:-Werror>)

# Sanitizers (docs/robustness.md). Whole-build flags, so the library, the tests and the fuzz
# replayers are all instrumented; OpenCV and the system libraries are not.
if(RELALT_SANITIZE)
  add_compile_options(-fsanitize=${RELALT_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${RELALT_SANITIZE})
endif()
if(RELALT_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "RELALT_BUILD_FUZZ needs Clang (libFuzzer): CC=clang CXX=clang++ or the fuzz preset")
  endif()
  # Line tables are enough for symbolized reports, and far cheaper to compile than -g.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -gline-tables-only)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(src)

if(RELALT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()
if(RELALT_BUILD_FUZZ OR (RELALT_BUILD_TESTS AND NOT RELALT_ESTIMATOR_ONLY))
  add_subdirectory(fuzz)
endif()
if(RELALT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(RELALT_BUILD_PYTHON)
  add_subdirectory(python)
endif()

# --- install + export (find_package(relalt), find_package(relalt COMPONENTS estimator)) ------
# Two export sets: the estimator's needs only Eigen, so a machine without OpenCV can use it.
install(TARGETS relalt_estimator relalt_estimator_full EXPORT relaltEstimatorTargets COMPONENT dev
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
if(NOT RELALT_ESTIMATOR_ONLY)
  install(TARGETS relalt relalt_overlay relalt_markers EXPORT relaltTargets COMPONENT dev
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
endif()
install(DIRECTORY include/ ${CMAKE_CURRENT_BINARY_DIR}/include/
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev)
set(RELALT_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/relalt)
install(EXPORT relaltEstimatorTargets NAMESPACE relalt:: DESTINATION ${RELALT_CMAKE_DIR} COMPONENT dev)
if(NOT RELALT_ESTIMATOR_ONLY)
  install(EXPORT relaltTargets NAMESPACE relalt:: DESTINATION ${RELALT_CMAKE_DIR} COMPONENT dev)
endif()
configure_package_config_file(cmake/relaltConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/relaltConfig.cmake INSTALL_DESTINATION ${RELALT_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/relaltConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/relaltConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/relaltConfigVersion.cmake
        DESTINATION ${RELALT_CMAKE_DIR} COMPONENT dev)

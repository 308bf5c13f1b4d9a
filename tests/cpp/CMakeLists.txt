include(GoogleTest)

# The test executables are compiled at -O1 (host and cross builds): half of a build's compile time
# is Eigen-heavy test code, and the library they test keeps the build's flags (-O3, -O2 in cross
# builds). The header-only estimator is also run at the build's level by the Python suite, the
# benchmarks, examples/onboard and estimator_vectors (compared between host and ARM value by
# value). Empty: the build's own level.
set(RELALT_TEST_OPT "-O1" CACHE STRING "Extra compile options of the host's test executables")

# Registers a test executable: each test case is its own ctest entry, or one entry per executable
# when sanitized or cross-built. Cross builds run them through CMAKE_CROSSCOMPILING_EMULATOR
# (qemu-user: cmake/toolchains/).
function(relalt_register_test name)
  if(RELALT_SANITIZE OR RELALT_BUILD_FUZZ)  # instrumented: malloc is ASan's, timings are ~5× slower
    target_compile_definitions(${name} PRIVATE RELALT_TEST_SANITIZED=1)
  endif()
  if(RELALT_SANITIZE OR RELALT_BUILD_FUZZ OR CMAKE_CROSSCOMPILING)  # Monte Carlo ÷ 4 (eigen_gtest.hpp)
    target_compile_definitions(${name} PRIVATE RELALT_TEST_SLOW=1)
  endif()
  if(RELALT_SANITIZE)
    target_sources(${name} PRIVATE ${PROJECT_SOURCE_DIR}/cmake/sanitizer_defaults.cpp)
  endif()
  if(RELALT_TEST_OPT AND NOT (RELALT_SANITIZE OR RELALT_BUILD_FUZZ))
    target_compile_options(${name} PRIVATE ${RELALT_TEST_OPT})
  endif()
  if(CMAKE_CROSSCOMPILING)
    # One ctest entry per executable: a process start costs ~0.3 s under qemu, ×700 test cases.
    # The Monte Carlo statistics (test names with MonteCarlo) are left to the host, which runs
    # them in full: emulated, they were 84 % of the suite's time, and the arithmetic they would
    # check on ARM is compared value by value with the host's by estimator_vectors.
    add_test(NAME ${name} COMMAND ${name} --gtest_filter=-*MonteCarlo*)
  elseif(RELALT_SANITIZE)
    # One ctest entry per executable (the same tests, all of them): ~0.3 s per process under ASan.
    add_test(NAME ${name} COMMAND ${name})
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120)
  endif()
endfunction()

# --- the estimator suite: Eigen + GoogleTest only, PX4's flags, also for ARM (docs/onboard.md) ---
# GoogleTest from Debian's sources (libgtest-dev ships them), compiled like the tests (no
# exceptions, no RTTI) and for the target: a cross build has no aarch64/armhf libgtest.
set(RELALT_GTEST_SOURCE_DIR "/usr/src/googletest/googletest" CACHE PATH
    "GoogleTest's sources (Debian package libgtest-dev), built for the estimator suite")
if(NOT EXISTS "${RELALT_GTEST_SOURCE_DIR}/src/gtest-all.cc")
  message(FATAL_ERROR " the estimator tests need GoogleTest's sources: apt-get install libgtest-dev (or -DRELALT_GTEST_SOURCE_DIR=<dir with src/gtest-all.cc>)")
endif()
find_package(Threads REQUIRED)
add_library(relalt_gtest_px4 STATIC ${RELALT_GTEST_SOURCE_DIR}/src/gtest-all.cc
                                    ${RELALT_GTEST_SOURCE_DIR}/src/gtest_main.cc)
target_include_directories(relalt_gtest_px4 SYSTEM PUBLIC ${RELALT_GTEST_SOURCE_DIR}/include
                           PRIVATE ${RELALT_GTEST_SOURCE_DIR})
target_compile_options(relalt_gtest_px4 PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-exceptions -fno-rtti>)
target_link_libraries(relalt_gtest_px4 PUBLIC Threads::Threads)

function(relalt_estimator_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE relalt::estimator_full relalt_px4 relalt_gtest_px4)
  relalt_register_test(${name})
endfunction()

relalt_estimator_test(test_frames)
relalt_estimator_test(test_altitude)
relalt_estimator_test(test_localization)
relalt_estimator_test(test_uncertainty)
relalt_estimator_test(test_shape)
relalt_estimator_test(test_filter)
relalt_estimator_test(test_bad_input)
# Two halves of one check, no allocation per frame: the estimator alone (PX4 flags, Eigen only),
# and the rest of the per-frame calls in the whole library's build (test_no_alloc_library below).
relalt_estimator_test(test_no_alloc_estimator)

# PX4's rules at the symbol level, on the compiled estimator (and so on what it instantiates from
# the headers): tests/cmake/check_symbols.cmake.
# Not in sanitized or fuzzing builds: their instrumentation brings its own runtime calls (Clang's
# ASan + UBSan build of shape.cpp references operator new).
if(NOT RELALT_SANITIZE AND NOT RELALT_BUILD_FUZZ)
  add_test(NAME estimator_symbols
           COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DFILES=$<TARGET_FILE:relalt_estimator_full>
                   -DMALLOC_ALLOWED=shape.cpp.o -P ${PROJECT_SOURCE_DIR}/tests/cmake/check_symbols.cmake)
endif()

# The estimator's outputs at 300 seeded poses as hex floats: a cross build compares its own
# (run under qemu) with the host's file, value by value (ULPs reported; docs/onboard.md). Built
# where it is used: the host's Release tree writes the file, cross trees compare.
set(RELALT_HOST_VECTORS "" CACHE FILEPATH
    "estimator_vectors' output on the host (x86-64): a cross build's ctest compares with it")
if(NOT RELALT_SANITIZE AND NOT RELALT_BUILD_FUZZ)
  add_executable(estimator_vectors estimator_vectors.cpp)
  target_link_libraries(estimator_vectors PRIVATE relalt::estimator_full relalt_px4)
endif()
if(CMAKE_CROSSCOMPILING)
  # The same with the header-only estimator contracted (-ffp-contract=fast, GCC's default for a
  # consumer on aarch64): how far FMA moves the results.
  add_executable(estimator_vectors_fma estimator_vectors.cpp)
  target_link_libraries(estimator_vectors_fma PRIVATE relalt::estimator_full)  # not relalt_px4: its -ffp-contract=off would win
  target_compile_options(estimator_vectors_fma PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-exceptions -fno-rtti -ffp-contract=fast>)
endif()
if(RELALT_HOST_VECTORS AND CMAKE_CROSSCOMPILING)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  foreach(v estimator_vectors estimator_vectors_fma)
    add_test(NAME ${v}_match_host
             COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/cmake/compare_vectors.py
                     --host ${RELALT_HOST_VECTORS} -- ${CMAKE_CROSSCOMPILING_EMULATOR} $<TARGET_FILE:${v}>)
  endforeach()
endif()

if(RELALT_ESTIMATOR_ONLY)
  return()
endif()

# --- everything else: OpenCV as the oracle (cv::projectPoints, cv::eigen, real photos) and the
# vision parts; Debian's GoogleTest.
find_package(GTest REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d imgcodecs)

set(RELALT_OPENCV_DATA_DIR "/usr/share/doc/opencv-doc/examples/data" CACHE PATH
    "OpenCV's sample data (Debian package opencv-doc): calibrated chessboard photos")

function(relalt_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE relalt::relalt relalt_warnings GTest::gtest GTest::gtest_main
                        ${OpenCV_LIBS})
  target_compile_definitions(${name} PRIVATE RELALT_OPENCV_DATA_DIR="${RELALT_OPENCV_DATA_DIR}")
  relalt_register_test(${name})
endfunction()

relalt_test(test_camera)
relalt_test(test_oracle)
relalt_test(test_real_images)
relalt_test(test_symmetric_eigen)
relalt_test(test_telemetry)
relalt_test(test_no_alloc_library)  # the other half of test_no_alloc_estimator
relalt_test(test_sim)
relalt_test(test_sim_image)
relalt_test(test_tracker)
relalt_test(test_tracker_seed)
relalt_test(test_tracker_surroundings)
target_include_directories(test_tracker_surroundings PRIVATE ${PROJECT_SOURCE_DIR}/src)  # tracker_surroundings.hpp
relalt_test(test_pipeline)
relalt_test(test_pipeline_shape)
relalt_test(test_fast_path)
relalt_test(test_overlay)
target_link_libraries(test_overlay PRIVATE relalt::overlay)

# Markers (relalt::markers, OpenCV's aruco): ViSP's AprilTag photo and benchmark (visp-images-data).
set(RELALT_VISP_DATA_DIR "/usr/share/visp-images-data/ViSP-images" CACHE PATH
    "ViSP's sample data (Debian package visp-images-data): the AprilTag photo with published corners")
relalt_test(test_markers)
target_link_libraries(test_markers PRIVATE relalt::markers)
target_include_directories(test_markers PRIVATE ${PROJECT_SOURCE_DIR}/src)  # apriltag_search.hpp
relalt_test(test_marker_pipeline)
target_link_libraries(test_marker_pipeline PRIVATE relalt::markers)
target_compile_definitions(test_markers PRIVATE RELALT_VISP_DATA_DIR="${RELALT_VISP_DATA_DIR}")
relalt_test(test_pad)  # the landing pad's fit (pad.hpp) and its search (markers.hpp)
target_link_libraries(test_pad PRIVATE relalt::markers)

# A source build without Eigen or OpenCV stops with one line naming the Debian packages.
foreach(dep_pkg "Eigen3|libeigen3-dev" "OpenCV|libopencv-dev libopencv-contrib-dev")
  string(REPLACE "|" ";" dep_pkg "${dep_pkg}")
  list(GET dep_pkg 0 dep)
  list(GET dep_pkg 1 pkg)
  add_test(NAME cmake_missing_${dep}
           COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DBIN=${CMAKE_CURRENT_BINARY_DIR}/missing_${dep}
                   -DDEP=${dep} "-DEXPECT=apt-get install ${pkg}" -P ${PROJECT_SOURCE_DIR}/tests/cmake/missing_dependency.cmake)
endforeach()

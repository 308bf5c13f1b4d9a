# relalt_bench: one Google Benchmark binary for every part (-DRELALT_BUILD_BENCH=ON). A part adds
# its bench_<part>.cpp to this list (no main() in it). bench_main.cpp holds main() and records
# the build in the benchmark context; bench_scenes.hpp makes varied, realistic frames.
find_package(benchmark REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs video)

set(RELALT_BENCH_SOURCES
  bench_main.cpp
  bench_estimator.cpp
  bench_tracker.cpp
  bench_per_frame.cpp
  bench_sim.cpp
)

add_executable(relalt_bench ${RELALT_BENCH_SOURCES})
target_link_libraries(relalt_bench PRIVATE relalt::relalt relalt_warnings benchmark::benchmark
                      ${OpenCV_LIBS})
set(RELALT_OPENCV_DATA_DIR "/usr/share/doc/opencv-doc/examples/data" CACHE PATH
    "OpenCV's sample data (Debian package opencv-doc)")
# Instruction counts of Tracker::update under callgrind (bench/README.md).
add_executable(relalt_tracker_instructions tracker_instructions.cpp)
target_link_libraries(relalt_tracker_instructions PRIVATE relalt::relalt relalt_warnings ${OpenCV_LIBS})
string(TOUPPER "${CMAKE_BUILD_TYPE}" _relalt_bt)
target_compile_definitions(relalt_tracker_instructions PRIVATE RELALT_OPENCV_DATA_DIR="${RELALT_OPENCV_DATA_DIR}")
target_compile_definitions(relalt_bench PRIVATE
  RELALT_OPENCV_DATA_DIR="${RELALT_OPENCV_DATA_DIR}"
  RELALT_BENCH_BUILD_TYPE="${CMAKE_BUILD_TYPE}"
  RELALT_BENCH_CXX_FLAGS="${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_relalt_bt}}"
  RELALT_BENCH_NATIVE=$<BOOL:${RELALT_NATIVE}>)

# Google Benchmark micro-benchmarks (-DRELALT_BUILD_BENCH=ON): one executable, relalt_bench.
find_package(benchmark REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs video)

set(RELALT_BENCH_SOURCES
  bench_tracker.cpp
)
add_executable(relalt_bench ${RELALT_BENCH_SOURCES})
target_link_libraries(relalt_bench PRIVATE relalt::relalt relalt_warnings benchmark::benchmark_main
                      ${OpenCV_LIBS})
set(RELALT_OPENCV_DATA_DIR "/usr/share/doc/opencv-doc/examples/data" CACHE PATH
    "OpenCV's sample data (Debian package opencv-doc)")
target_compile_definitions(relalt_bench PRIVATE RELALT_OPENCV_DATA_DIR="${RELALT_OPENCV_DATA_DIR}")

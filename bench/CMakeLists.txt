# relalt_bench: one Google Benchmark binary for every room. A room adds its source to this list.
# bench_main.cpp holds main() and records the build in the benchmark context;
# bench_scenes.hpp makes varied, realistic frames for any room's benchmark.
find_package(benchmark REQUIRED)

set(RELALT_BENCH_SOURCES
  bench_main.cpp
  bench_estimator.cpp
)

add_executable(relalt_bench ${RELALT_BENCH_SOURCES})
target_link_libraries(relalt_bench PRIVATE relalt::relalt relalt_warnings benchmark::benchmark)
string(TOUPPER "${CMAKE_BUILD_TYPE}" _relalt_bt)
target_compile_definitions(relalt_bench PRIVATE
  RELALT_BENCH_BUILD_TYPE="${CMAKE_BUILD_TYPE}"
  RELALT_BENCH_CXX_FLAGS="${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_relalt_bt}}"
  RELALT_BENCH_NATIVE=$<BOOL:${RELALT_NATIVE}>)

// relalt_bench's main(): Google Benchmark's, plus the build in the context block (and in the
// JSON output's "context"), so a figure is never read without its build type and flags.
#include <benchmark/benchmark.h>

#include <string>

#include "relalt/version.hpp"

#ifndef RELALT_BENCH_BUILD_TYPE
#define RELALT_BENCH_BUILD_TYPE "unknown"
#endif
#ifndef RELALT_BENCH_CXX_FLAGS
#define RELALT_BENCH_CXX_FLAGS ""
#endif
#ifndef RELALT_BENCH_NATIVE
#define RELALT_BENCH_NATIVE 0
#endif

namespace {
std::string compiler() {
#if defined(__clang__)
  return "clang " __clang_version__;
#elif defined(__GNUC__)
  return "gcc " __VERSION__;
#else
  return "unknown";
#endif
}
}  // namespace

int main(int argc, char** argv) {
  benchmark::AddCustomContext("relalt_version", RELALT_VERSION_STRING);
  benchmark::AddCustomContext("build_type", RELALT_BENCH_BUILD_TYPE);
  benchmark::AddCustomContext("cxx_flags", RELALT_BENCH_CXX_FLAGS);
  benchmark::AddCustomContext("march_native", RELALT_BENCH_NATIVE ? "on" : "off");
  benchmark::AddCustomContext("compiler", compiler());
#ifndef NDEBUG
  benchmark::AddCustomContext("assertions", "ON (NDEBUG not defined): figures are not representative");
#endif
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

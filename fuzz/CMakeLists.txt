# fuzz/ — fuzz harnesses. One line per harness: relalt_fuzzer(<name>) builds fuzz/<name>.cpp
# (which defines LLVMFuzzerTestOneInput) and uses the seeds in fuzz/corpus/<name>/.
#
#   RELALT_BUILD_FUZZ=ON (Clang only; the `fuzz` and `asan` presets): a libFuzzer executable
#       <name>, instrumented with ASan + UBSan (see the top-level CMakeLists.txt). scripts/fuzz.sh
#       runs each one for a while; docs/robustness.md has the long-run command.
#   with tests on (any compiler): the same source linked with replay_main.cpp (<name>_replay, or
#       <name> without RELALT_BUILD_FUZZ), and a ctest entry fuzz_replay.<name> that runs it over
#       the committed corpus, so the seeds and every input that ever failed stay regression tests.
#   Both in one tree (the asan preset, CI) share one instrumented build of the library, and the
#   harness's own object (compiled once for both executables).
function(relalt_fuzzer name)
  set(corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  add_library(${name}_harness OBJECT ${name}.cpp)
  target_link_libraries(${name}_harness PRIVATE relalt::relalt relalt_warnings)
  if(RELALT_BUILD_FUZZ)
    add_executable(${name} $<TARGET_OBJECTS:${name}_harness>)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(${name} PRIVATE relalt::relalt relalt_warnings)
    set_property(GLOBAL APPEND PROPERTY RELALT_FUZZERS ${name})
  endif()
  if(RELALT_BUILD_TESTS)
    set(replay ${name})
    if(RELALT_BUILD_FUZZ)
      set(replay ${name}_replay)
    endif()
    add_executable(${replay} $<TARGET_OBJECTS:${name}_harness> $<TARGET_OBJECTS:relalt_fuzz_replay_main>)
    target_link_libraries(${replay} PRIVATE relalt::relalt relalt_warnings)
    add_test(NAME fuzz_replay.${name} COMMAND ${replay} ${corpus})
  endif()
endfunction()

if(RELALT_BUILD_TESTS)
  # The replay driver (and under a sanitizer its defaults), compiled once for every harness.
  add_library(relalt_fuzz_replay_main OBJECT replay_main.cpp)
  if(RELALT_SANITIZE)
    target_sources(relalt_fuzz_replay_main PRIVATE ${PROJECT_SOURCE_DIR}/cmake/sanitizer_defaults.cpp)
  endif()
  target_link_libraries(relalt_fuzz_replay_main PRIVATE relalt_warnings)
endif()

relalt_fuzzer(fuzz_estimate)   # estimate(), estimate_batch(), localize_flat()
relalt_fuzzer(fuzz_camera)     # project(), unproject() with distortion
relalt_fuzzer(fuzz_telemetry)  # TelemetryBuffer: push/at/at_frame/clear/set_options against a shadow copy
relalt_fuzzer(fuzz_tracker)    # Tracker init/update on synthetic frames of fuzzed size, type and content

# The list scripts/fuzz.sh runs.
get_property(_fuzzers GLOBAL PROPERTY RELALT_FUZZERS)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/fuzzers.txt "")
foreach(f IN LISTS _fuzzers)
  file(APPEND ${CMAKE_CURRENT_BINARY_DIR}/fuzzers.txt "${f}\n")
endforeach()

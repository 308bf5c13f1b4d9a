# relalt's estimator on a Cortex-M7, bare metal (QEMU mps2-an500). A project of its own, built
# with cmake/toolchains/cortex-m7.cmake by scripts/cortex-m7.sh; it takes relalt's headers and
# src/filter.cpp straight from the source tree (no OpenCV, no host build needed).
cmake_minimum_required(VERSION 3.20)
project(relalt_cortex_m7 C CXX)

if(NOT CMAKE_CROSSCOMPILING OR NOT CMAKE_SYSTEM_PROCESSOR STREQUAL "cortex-m7")
  message(FATAL_ERROR "configure with --toolchain cmake/toolchains/cortex-m7.cmake")
endif()
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE MinSizeRel)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

get_filename_component(RELALT_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)
find_path(EIGEN3_INCLUDE_DIR Eigen/Core PATHS /usr/include/eigen3 NO_CMAKE_FIND_ROOT_PATH REQUIRED)

# Warnings as the brief sets them; Eigen is -isystem (its own warnings are not ours), relalt's
# headers are not.
set(M7_WARN -Wall -Wextra -Wdouble-promotion -Wshadow -Werror)

# The estimator code: the out-of-line entry points (the inline headers) and the filter. Stack
# usage (.su) and call graphs (.ci) come out next to the objects, for stack_report.py.
add_library(m7_estimator OBJECT entries.cpp ${RELALT_ROOT}/src/filter.cpp)
target_include_directories(m7_estimator PUBLIC ${RELALT_ROOT}/include ${CMAKE_CURRENT_SOURCE_DIR}
                           ${RELALT_ROOT}/tests/cpp)  # pinhole_oracle.hpp, the self-test's projection
target_include_directories(m7_estimator SYSTEM PUBLIC ${EIGEN3_INCLUDE_DIR})
target_compile_options(m7_estimator PRIVATE ${M7_WARN} -fstack-usage -fcallgraph-info=su)

add_library(m7_startup OBJECT startup.c)
target_compile_options(m7_startup PRIVATE ${M7_WARN})

set(M7_LINK
    -nostartfiles -T${CMAKE_CURRENT_SOURCE_DIR}/mps2_an500.ld
    --specs=nano.specs --specs=nosys.specs
    # The heap guard of selftest.cpp: every entry into newlib's allocator goes through it.
    -Wl,--wrap=malloc -Wl,--wrap=_malloc_r -Wl,--wrap=calloc -Wl,--wrap=_calloc_r
    -Wl,--wrap=realloc -Wl,--wrap=_realloc_r)

function(m7_image name)
  add_executable(${name} ${ARGN} $<TARGET_OBJECTS:m7_estimator> $<TARGET_OBJECTS:m7_startup>)
  set_target_properties(${name} PROPERTIES SUFFIX ".elf")
  target_link_libraries(${name} PRIVATE m7_estimator)
  target_compile_options(${name} PRIVATE ${M7_WARN} -fstack-usage -fcallgraph-info=su)
  target_link_options(${name} PRIVATE ${M7_LINK} -Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/${name}.map)
  set_property(TARGET ${name} APPEND PROPERTY LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mps2_an500.ld)
endfunction()

m7_image(selftest selftest.cpp)
m7_image(bench bench.cpp)
# The same self-test with a wrong expected h: it must fail (proves the test can fail).
m7_image(selftest_fault selftest.cpp)
target_compile_definitions(selftest_fault PRIVATE RELALT_M7_INJECT_FAULT=1)

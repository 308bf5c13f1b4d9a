# Onboard use of the estimator (docs/onboard.md): finds an installed relalt with
# find_package(relalt COMPONENTS estimator) — Eigen only, no OpenCV needed — and builds a flight
# loop with PX4's flags. Built by CI for x86-64 and (cross, run under qemu) aarch64.
cmake_minimum_required(VERSION 3.18)
project(relalt_onboard LANGUAGES CXX)
find_package(relalt 0.1 REQUIRED COMPONENTS estimator)
add_executable(relalt_onboard main.cpp target_altitude_module.cpp)
target_link_libraries(relalt_onboard PRIVATE relalt::estimator_full)
target_compile_options(relalt_onboard PRIVATE -fno-exceptions -fno-rtti -Wall -Wextra -Wdouble-promotion
                       -Wshadow -Werror)

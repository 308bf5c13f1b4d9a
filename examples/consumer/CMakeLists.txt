# A downstream project: finds the installed relalt with find_package and links relalt::relalt.
cmake_minimum_required(VERSION 3.18)
project(relalt_consumer LANGUAGES CXX)
find_package(relalt 0.1 REQUIRED)
add_executable(relalt_consumer main.cpp)
target_link_libraries(relalt_consumer PRIVATE relalt::relalt)
add_executable(relalt_consumer_overlay overlay.cpp)
target_link_libraries(relalt_consumer_overlay PRIVATE relalt::overlay)

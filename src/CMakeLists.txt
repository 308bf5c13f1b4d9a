add_library(relalt STATIC
  status.cpp
  batch.cpp
  filter.cpp
  telemetry.cpp
  sim.cpp
  tracker.cpp
  pipeline.cpp
)
add_library(relalt::relalt ALIAS relalt)
target_compile_features(relalt PUBLIC cxx_std_17)
target_include_directories(relalt PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(relalt PUBLIC Eigen3::Eigen ${OpenCV_LIBS} PRIVATE $<BUILD_INTERFACE:relalt_warnings>)
set_target_properties(relalt PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME relalt)
if(RELALT_NATIVE)
  target_compile_options(relalt PUBLIC $<BUILD_INTERFACE:-march=native>)
endif()
# The sim's per-pixel ground mapping is written branch-free to vectorize; GCC only if-converts
# its float compares without trapping math (FP exceptions are never enabled here).
set_source_files_properties(sim.cpp PROPERTIES COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU,Clang>:-fno-trapping-math>")

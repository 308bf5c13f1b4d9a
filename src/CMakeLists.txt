add_library(relalt STATIC
  status.cpp
  batch.cpp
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
  # -ffp-contract=off: with FMA available GCC would fuse multiply-adds differently in the
  # vectorized batch loop and in scalar estimate(); unfused, both give the same bits.
  target_compile_options(relalt PUBLIC $<BUILD_INTERFACE:-march=native -ffp-contract=off>)
endif()
# The batch loop's square roots vectorize only when they need not set errno (relalt never reads
# errno; results are unchanged).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(batch.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno")
endif()

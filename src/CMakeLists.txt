# relalt::estimator — the per-frame math, header-only, Eigen only: status, frames, camera, angles,
# altitude, localization, symmetric_eigen, uncertainty (umbrella relalt/estimator.hpp). What a flight
# controller links (docs/onboard.md).
add_library(relalt_estimator INTERFACE)
add_library(relalt::estimator ALIAS relalt_estimator)
target_compile_features(relalt_estimator INTERFACE cxx_std_17)
target_include_directories(relalt_estimator INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(relalt_estimator INTERFACE Eigen3::Eigen)
set_target_properties(relalt_estimator PROPERTIES EXPORT_NAME estimator)

# relalt::estimator_full — the estimator plus its compiled parts (each ~20-55 s of GCC's front end:
# kept out of the headers): the known-shape fit, the target filter, the batch loops. Eigen only,
# built with PX4's flags (no exceptions, no RTTI).
add_library(relalt_estimator_full STATIC shape.cpp pad.cpp filter.cpp batch.cpp)
add_library(relalt::estimator_full ALIAS relalt_estimator_full)
target_link_libraries(relalt_estimator_full PUBLIC relalt_estimator PRIVATE $<BUILD_INTERFACE:relalt_px4>)
set_target_properties(relalt_estimator_full PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME estimator_full)
# The batch loop's square roots vectorize only when they need not set errno (relalt never reads
# errno; results are unchanged); no FMA contraction, so the vector loops give estimate()'s bits.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(batch.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-ffp-contract=off")
endif()
# estimate_batch's vector loops are also compiled for AVX2 and picked at load time on CPUs that
# have it (GCC/Clang function multi-versioning, x86-64 only; the library stays portable).
option(RELALT_MULTIVERSION "Compile estimate_batch's loops for AVX2 too, chosen at run time" ON)
if(NOT RELALT_MULTIVERSION)
  set_property(SOURCE batch.cpp APPEND PROPERTY COMPILE_DEFINITIONS RELALT_NO_MULTIVERSION)
endif()
if(RELALT_NATIVE)
  # -ffp-contract=off: with FMA available GCC would fuse multiply-adds differently in the
  # vectorized batch loop and in scalar estimate(); unfused, both give the same bits.
  target_compile_options(relalt_estimator_full PUBLIC $<BUILD_INTERFACE:-march=native -ffp-contract=off>)
endif()
if(RELALT_ESTIMATOR_ONLY)
  return()
endif()

# relalt::relalt — the whole library: the estimator, telemetry, the simulator, the tracker and the
# pipeline (OpenCV).
add_library(relalt STATIC
  telemetry.cpp
  # the simulator, by job (src/sim/simulator_impl.hpp lists them)
  sim/presets.cpp
  sim/validate.cpp
  sim/ground_photo.cpp
  sim/texture.cpp
  sim/simulator.cpp
  sim/trajectory.cpp
  sim/telemetry.cpp
  sim/scene.cpp
  sim/render.cpp
  sim/effects.cpp
  tracker.cpp
  tracker_seed.cpp
  tracker_surroundings.cpp
  pipeline.cpp
)
add_library(relalt::relalt ALIAS relalt)
# C++17 and the include directories come with relalt::estimator (through estimator_full).
target_link_libraries(relalt PUBLIC relalt_estimator_full ${OpenCV_LIBS} PRIVATE $<BUILD_INTERFACE:relalt_warnings>)
set_target_properties(relalt PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME relalt)
# The sim's per-pixel ground mapping (sim/render.cpp) is written branch-free to vectorize; GCC
# only if-converts its float compares without trapping math (FP exceptions are never enabled here).
set_source_files_properties(sim/render.cpp PROPERTIES COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU,Clang>:-fno-trapping-math>")
# The simulator's files, split by job for the reader, compile as one unity source (render.cpp,
# with its own flag, apart): each includes the estimator's headers, whose instantiations cost
# more than the file's own code, so nine compiles of them cost a cold build ~1.5 min of CPU.
set_target_properties(relalt PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
set_source_files_properties(sim/presets.cpp sim/validate.cpp sim/ground_photo.cpp sim/texture.cpp sim/simulator.cpp
                            sim/trajectory.cpp sim/telemetry.cpp sim/scene.cpp sim/effects.cpp
                            PROPERTIES UNITY_GROUP sim)

# The overlay (pictures of what was tracked: overlay.hpp) writes PNGs and videos, so it needs
# OpenCV's imgcodecs and videoio; the flight library above does not, so it is its own target.
find_package(OpenCV REQUIRED COMPONENTS ${RELALT_OVERLAY_OPENCV_COMPONENTS})
add_library(relalt_overlay STATIC overlay.cpp)
add_library(relalt::overlay ALIAS relalt_overlay)
target_link_libraries(relalt_overlay PUBLIC relalt opencv_imgproc opencv_imgcodecs opencv_videoio
                      PRIVATE $<BUILD_INTERFACE:relalt_warnings>)
set_target_properties(relalt_overlay PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME overlay)

# The markers (markers.hpp) detects ArUco/AprilTag markers with OpenCV's contrib module
# aruco; the flight library stays contrib-free (the sim takes marker cells from its caller).
find_package(OpenCV REQUIRED COMPONENTS ${RELALT_MARKERS_OPENCV_COMPONENTS})
add_library(relalt_markers STATIC markers.cpp marker_edges.cpp apriltag_search.cpp)
add_library(relalt::markers ALIAS relalt_markers)
target_link_libraries(relalt_markers PUBLIC relalt opencv_core opencv_imgproc opencv_aruco
                      PRIVATE $<BUILD_INTERFACE:relalt_warnings>)
# The AprilTag 3 library (Debian's libapriltag-dev), when found, for the full-frame search of
# AprilTag markers (src/apriltag_search.hpp says why); without it OpenCV's search is used.
option(RELALT_WITH_APRILTAG "Search whole frames for AprilTag markers with the AprilTag 3 library when it is found" ON)
set(RELALT_APRILTAG_FOUND FALSE)
if(RELALT_WITH_APRILTAG)
  find_package(apriltag CONFIG QUIET)
  if(apriltag_FOUND)
    set(RELALT_APRILTAG_FOUND TRUE)
    target_link_libraries(relalt_markers PRIVATE apriltag::apriltag)
    target_compile_definitions(relalt_markers PRIVATE RELALT_WITH_APRILTAG RELALT_APRILTAG_VERSION="${apriltag_VERSION}")
  endif()
endif()
set(RELALT_APRILTAG_FOUND ${RELALT_APRILTAG_FOUND} PARENT_SCOPE)
message(STATUS "relalt: markers' full-frame search with the AprilTag 3 library: ${RELALT_APRILTAG_FOUND}")
set_target_properties(relalt_markers PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME markers)

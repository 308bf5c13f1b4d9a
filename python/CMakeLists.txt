find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 3.0 CONFIG REQUIRED)

# One source per part of the library; module.cpp registers them all into relalt._core. They are
# compiled once, as an object library, for every module this tree links (_core and, with
# RELALT_WHEEL_OPENCV_DIR, _core_wheel).
set(RELALT_CORE_SOURCES
  src/module.cpp
  src/common.cpp
  src/image.cpp
  src/bind_estimator.cpp
  src/bind_uncertainty.cpp
  src/noise_args.cpp
  src/bind_shape.cpp
  src/bind_pad.cpp
  src/bind_filter.cpp
  src/bind_telemetry.cpp
  src/bind_sim.cpp
  src/bind_tracker.cpp
  src/bind_pipeline.cpp
  src/bind_io.cpp
  src/bind_overlay.cpp
  src/bind_markers.cpp
)
# relalt run: video/image-folder reading and the calibration YAML (the library itself needs neither).
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs videoio)
add_library(relalt_core_objects OBJECT ${RELALT_CORE_SOURCES})
target_link_libraries(relalt_core_objects PRIVATE pybind11::module relalt::relalt relalt::overlay relalt::markers
                      relalt_warnings ${OpenCV_LIBS})
# As pybind11_add_module compiles its own sources: hidden visibility, position-independent.
set_target_properties(relalt_core_objects PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
                      POSITION_INDEPENDENT_CODE ON)
# Compiled as two unity sources: each binding file includes pybind11 and the header-only
# estimator, whose Eigen instantiations cost GCC more than the file's own code (~10-20 s each);
# merged, they are paid once per batch (a cold build of the bindings: ~2.5x less CPU). bind_sim
# brings relalt::sim's names into scope, so it stays on its own.
option(RELALT_UNITY_BINDINGS "Compile the Python bindings as unity sources (faster cold builds)" ON)
if(RELALT_UNITY_BINDINGS)
  set_target_properties(relalt_core_objects PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 7)
  set_source_files_properties(src/bind_sim.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
endif()

# A module from those objects and linkage.cpp (which says how OpenCV is linked: opencv_info()).
# NO_EXTRAS: no link-time optimization, which would compile every object again at each module's
# link (the objects would hold GCC's IR only); stripped in Release as pybind11 does.
function(relalt_python_module name opencv_shared)
  pybind11_add_module(${name} NO_EXTRAS src/linkage.cpp $<TARGET_OBJECTS:relalt_core_objects>)
  target_compile_definitions(${name} PRIVATE RELALT_OPENCV_SHARED=${opencv_shared})
  if(CMAKE_BUILD_TYPE MATCHES "^(Release|MinSizeRel)$")
    pybind11_strip(${name})
  endif()
endfunction()

relalt_python_module(_core $<BOOL:${OpenCV_SHARED}>)
target_link_libraries(_core PRIVATE relalt::relalt relalt::overlay relalt::markers ${OpenCV_LIBS})
install(TARGETS _core LIBRARY DESTINATION relalt COMPONENT python)

# The type stubs, generated from the built _core by pybind11-stubgen (make_stubs.py; a build
# requirement in pyproject.toml) into stubs/relalt/_core/ and installed beside the module, in both
# components (the wheel's module is linked from the same objects: the same signatures). A failed
# generation fails the build.
option(RELALT_PYTHON_STUBS "Generate relalt._core's type stubs from the built module (pybind11-stubgen)" ON)
if(RELALT_PYTHON_STUBS)
  set(RELALT_STUBS_DIR ${CMAKE_CURRENT_BINARY_DIR}/stubs/relalt/_core)
  set(_stub_env)
  if(RELALT_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # The sanitized module needs its runtime preloaded into the interpreter (as scripts/asan-pytest.sh).
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so OUTPUT_VARIABLE _asan OUTPUT_STRIP_TRAILING_WHITESPACE)
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.so.6 OUTPUT_VARIABLE _stdcxx OUTPUT_STRIP_TRAILING_WHITESPACE)
    set(_stub_env ${CMAKE_COMMAND} -E env LD_PRELOAD=${_asan}:${_stdcxx} PYTHONMALLOC=malloc ASAN_OPTIONS=detect_leaks=0)
  endif()
  add_custom_command(
    OUTPUT ${RELALT_STUBS_DIR}/__init__.pyi ${RELALT_STUBS_DIR}/sim.pyi
    COMMAND ${_stub_env} ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/make_stubs.py $<TARGET_FILE:_core>
            ${CMAKE_CURRENT_BINARY_DIR}/stubs
    DEPENDS _core $<TARGET_FILE:_core> ${CMAKE_CURRENT_SOURCE_DIR}/make_stubs.py
    COMMENT "Generating relalt._core's type stubs from the built module (pybind11-stubgen)"
    VERBATIM)
  add_custom_target(relalt_stubs ALL DEPENDS ${RELALT_STUBS_DIR}/__init__.pyi ${RELALT_STUBS_DIR}/sim.pyi)
  foreach(component python python_wheel)
    install(FILES ${RELALT_STUBS_DIR}/__init__.pyi ${RELALT_STUBS_DIR}/sim.pyi DESTINATION relalt/_core
            COMPONENT ${component})
  endforeach()
endif()
if(NOT OpenCV_SHARED)
  # A static OpenCV's API symbols stay private to _core, so they cannot clash with the cv2 module
  # (its own OpenCV) loaded into the same interpreter.
  target_link_options(_core PRIVATE "LINKER:--exclude-libs,ALL")
endif()

# The wheel's module from the same objects: relalt's archives and a static OpenCV 4.6
# (scripts/opencv-static.sh) instead of this build's OpenCV. Valid because both OpenCVs are the
# same release, whose headers scripts/wheel.sh compares before it builds from such a tree.
# Installed as relalt/_core by the component python_wheel (scripts/wheel.sh).
set(RELALT_WHEEL_OPENCV_DIR "" CACHE PATH
    "A static OpenCV install prefix: also link relalt._core against it (target _core_wheel, install component python_wheel)")
if(RELALT_WHEEL_OPENCV_DIR)
  file(GLOB _ocv_archives "${RELALT_WHEEL_OPENCV_DIR}/lib/libopencv_*.a"
                          "${RELALT_WHEEL_OPENCV_DIR}/lib/opencv4/3rdparty/*.a")
  if(NOT _ocv_archives)
    message(FATAL_ERROR " RELALT_WHEEL_OPENCV_DIR=${RELALT_WHEEL_OPENCV_DIR} has no static OpenCV (lib/libopencv_*.a)")
  endif()
  find_package(Threads REQUIRED)
  relalt_python_module(_core_wheel 0)
  set_target_properties(_core_wheel PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/wheel)
  # The archives by file, not the targets: relalt::relalt's interface names this build's OpenCV.
  add_dependencies(_core_wheel relalt relalt_overlay relalt_markers relalt_estimator_full)
  target_link_libraries(_core_wheel PRIVATE
    $<TARGET_FILE:relalt_markers> $<TARGET_FILE:relalt_overlay> $<TARGET_FILE:relalt> $<TARGET_FILE:relalt_estimator_full>
    -Wl,--start-group ${_ocv_archives} -Wl,--end-group Threads::Threads ${CMAKE_DL_LIBS} m rt)
  if(RELALT_APRILTAG_FOUND)  # relalt_markers' dependency, by target (auditwheel copies the .so into the wheel)
    target_link_libraries(_core_wheel PRIVATE apriltag::apriltag)
  endif()
  target_link_options(_core_wheel PRIVATE "LINKER:--exclude-libs,ALL")
  install(FILES $<TARGET_FILE:_core_wheel> DESTINATION relalt COMPONENT python_wheel)
endif()

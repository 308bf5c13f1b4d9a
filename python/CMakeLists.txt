find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 3.0 CONFIG REQUIRED)

# One source per room; module.cpp registers them all into relalt._core.
pybind11_add_module(_core
  src/module.cpp
  src/common.cpp
  src/image.cpp
  src/bind_estimator.cpp
  src/bind_uncertainty.cpp
  src/noise_args.cpp
  src/bind_shape.cpp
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
target_link_libraries(_core PRIVATE relalt::relalt relalt::overlay relalt::markers relalt_warnings ${OpenCV_LIBS})
install(TARGETS _core LIBRARY DESTINATION relalt COMPONENT python)
# opencv_info()["shared"]: the wheel links a static OpenCV (scripts/opencv-static.sh), a source
# install Debian's shared one; tests/python/test_linkage.py checks the loader agrees.
target_compile_definitions(_core PRIVATE RELALT_OPENCV_SHARED=$<BOOL:${OpenCV_SHARED}>)
if(NOT OpenCV_SHARED)
  # A static OpenCV's API symbols stay private to _core, so they cannot clash with the cv2 module
  # (its own OpenCV) loaded into the same interpreter.
  target_link_options(_core PRIVATE "LINKER:--exclude-libs,ALL")
endif()

// relalt._core: the compiled half of the relalt package. One bind_<part>() per header (docs/design.md, Architecture).
#include <pybind11/pybind11.h>

#include "relalt/version.hpp"

namespace relalt::bind {
void bind_estimator(pybind11::module_& m);
void bind_uncertainty(pybind11::module_& m);
void bind_shape(pybind11::module_& m);
void bind_pad(pybind11::module_& m);
void bind_filter(pybind11::module_& m);
void bind_telemetry(pybind11::module_& m);
void bind_sim(pybind11::module_& m);
void bind_tracker(pybind11::module_& m);
void bind_pipeline(pybind11::module_& m);
void bind_io(pybind11::module_& m);
void bind_overlay(pybind11::module_& m);
void bind_markers(pybind11::module_& m);
}  // namespace relalt::bind

PYBIND11_MODULE(_core, m) {
  m.doc() = "relalt compiled core (use the relalt package, not this module)";
  m.attr("__version__") = RELALT_VERSION_STRING;
  relalt::bind::bind_estimator(m);
  relalt::bind::bind_uncertainty(m);
  relalt::bind::bind_shape(m);
  relalt::bind::bind_pad(m);
  relalt::bind::bind_filter(m);
  relalt::bind::bind_telemetry(m);
  relalt::bind::bind_sim(m);
  relalt::bind::bind_tracker(m);
  relalt::bind::bind_pipeline(m);
  relalt::bind::bind_io(m);
  relalt::bind::bind_overlay(m);
  relalt::bind::bind_markers(m);
}

// Shared conversions for the bindings: numpy/sequence → Eigen with errors that name the argument.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <initializer_list>
#include <string>

#include "relalt/camera.hpp"
#include "relalt/frames.hpp"
#include "relalt/status.hpp"

namespace relalt::bind {

namespace py = pybind11;
using DArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// obj as a C-contiguous float64 array (a copy only when needed: any layout, stride or byte order
/// is read correctly). TypeError naming `name` for non-numeric input (strings, objects, complex)
/// and for masked arrays (their mask would be lost).
DArray as_array(py::handle obj, const char* name);

/// ValueError naming `name` unless a.shape == shape (-1: any extent).
void check_shape(const DArray& a, const char* name, std::initializer_list<py::ssize_t> shape);

/// ValueError "<name> must have shape <expected>, got (...)" (for arguments taking several shapes).
[[noreturn]] void shape_error(const DArray& a, const char* name, const char* expected);

/// Python's own argument binding for a function taking `names` (the first `max_positional` may be
/// positional, the first `required` must be given): out[i] is the object passed for names[i], or
/// a null handle. TypeError as Python words it for too many positional arguments, an unknown or
/// repeated keyword, a missing required argument. One pass over the keywords actually given.
void parse_arguments(const char* fn, const char* const* names, std::size_t n, std::size_t max_positional,
                     std::size_t required, const py::args& args, const py::kwargs& kwargs, py::handle* out);

/// obj as a relalt.Intrinsics; TypeError naming `name` otherwise.
const Intrinsics& intrinsics_arg(py::handle obj, const char* name);

/// A number for an error message: %g (6 significant digits: "0", "-2", "1e-317", "inf").
std::string num(double v);

/// Not the zero vector (a tiny one is fine: only the direction of a plane normal matters).
bool nonzero(const Vec3& v);

/// ValueError naming `name` if any element is NaN or Inf.
void check_finite(const DArray& a, const char* name);

/// A finite real scalar, TypeError/ValueError naming `name`.
double finite_scalar(py::handle obj, const char* name);

Vec2 vec2(py::handle obj, const char* name);
Vec3 vec3(py::handle obj, const char* name);
Mat3 mat3(py::handle obj, const char* name);

/// The mount named as in the Python API ('opencv' or 'paper').
Mount parse_mount(const std::string& mount);
/// A rotation matrix (orthonormal within tol, det +1), ValueError naming `name` otherwise.
Mat3 rotation(py::handle obj, const char* name, double tol = 1e-6);

/// Raises for a failed status: relalt.GeometryError (a ValueError carrying .status) for
/// degenerate geometry, ValueError for invalid input. `context` names the call or argument.
/// The bindings check finiteness first, so non_finite_input from the core means finite input out
/// of range (a result would overflow or underflow): `range_args` names the arguments whose
/// magnitude to check.
[[noreturn]] void raise_status(Status s, const char* context, const char* range_args = nullptr);

/// "(2, 3)" for an array's shape, for messages.
std::string shape_str(const py::array& a);

}  // namespace relalt::bind

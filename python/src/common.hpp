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

/// Typed arguments (and a few results): a binding takes the object as passed (any object: these never reject one) and
/// converts it itself, with its own messages (as_array, finite_scalar, ...); the type only names,
/// in the signature pybind11 generates and so in the type stub (python/make_stubs.py), what the
/// conversion accepts. Otherwise the same as a py::handle parameter.
namespace typed {
inline bool any_object(PyObject*) { return true; }
#define RELALT_TYPED_ARGUMENT(Name) \
  class Name : public py::object { \
   public: \
    PYBIND11_OBJECT_DEFAULT(Name, object, any_object) \
  };
RELALT_TYPED_ARGUMENT(ArrayLike)     // numpy.typing.ArrayLike: as_array, vec3, rotation, ...
RELALT_TYPED_ARGUMENT(OptArrayLike)  // the same or None
RELALT_TYPED_ARGUMENT(Float)         // typing.SupportsFloat: finite_scalar
RELALT_TYPED_ARGUMENT(OptFloat)      // the same or None
RELALT_TYPED_ARGUMENT(Int)           // typing.SupportsIndex: an int or numpy integer, not a bool
RELALT_TYPED_ARGUMENT(OptInt)        // the same or None
RELALT_TYPED_ARGUMENT(Integer)       // a Python int only (isinstance int), not a bool
RELALT_TYPED_ARGUMENT(OptInteger)    // the same or None
RELALT_TYPED_ARGUMENT(OptIndices)    // an iterable of integers, or None
RELALT_TYPED_ARGUMENT(Bool)          // bool (or numpy.bool_)
RELALT_TYPED_ARGUMENT(OptBool)       // the same or None
RELALT_TYPED_ARGUMENT(Str)           // str
RELALT_TYPED_ARGUMENT(Strs)          // a list or tuple of str
RELALT_TYPED_ARGUMENT(Image)         // numpy uint8 (H, W), (H, W, 1) or (H, W, 3)
RELALT_TYPED_ARGUMENT(OptImage)      // the same or None
RELALT_TYPED_ARGUMENT(Images)        // a sequence of them
RELALT_TYPED_ARGUMENT(Estimate)      // a relalt.EstimateWithCovariance
RELALT_TYPED_ARGUMENT(ArrayLikeOrEstimate)  // an ArrayLike or a relalt.EstimateWithCovariance
RELALT_TYPED_ARGUMENT(OptTrackerOptions)    // a relalt.TrackerOptions or None
RELALT_TYPED_ARGUMENT(IntrinsicsArg)        // a relalt.Intrinsics (intrinsics_arg)
RELALT_TYPED_ARGUMENT(OptMarkerPad)         // a relalt.MarkerPad or None
RELALT_TYPED_ARGUMENT(OptF64)        // a result: a float64 array, or None
RELALT_TYPED_ARGUMENT(F64)           // a result: a float64 array (Image is a uint8 one)
RELALT_TYPED_ARGUMENT(ArrayDict)     // a result: a dict of arrays
RELALT_TYPED_ARGUMENT(OptionsDict)   // a result: TrackerOptions as keyword arguments
RELALT_TYPED_ARGUMENT(OpenCVInfo)    // a result: opencv_info()
RELALT_TYPED_ARGUMENT(SheetAndLayout)  // a result: contact_sheet()
RELALT_TYPED_ARGUMENT(PointStates)   // a result: a tuple of PointState
#undef RELALT_TYPED_ARGUMENT
}  // namespace typed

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

namespace pybind11::detail {
#define RELALT_TYPED_NAME(Name, text) \
  template <> \
  struct handle_type_name<relalt::bind::typed::Name> { \
    static constexpr auto name = const_name(text); \
  };
RELALT_TYPED_NAME(ArrayLike, "numpy.typing.ArrayLike")
RELALT_TYPED_NAME(OptArrayLike, "numpy.typing.ArrayLike | None")
RELALT_TYPED_NAME(Float, "typing.SupportsFloat")
RELALT_TYPED_NAME(OptFloat, "typing.SupportsFloat | None")
RELALT_TYPED_NAME(Int, "typing.SupportsIndex")
RELALT_TYPED_NAME(OptInt, "typing.SupportsIndex | None")
RELALT_TYPED_NAME(Integer, "int")
RELALT_TYPED_NAME(OptInteger, "int | None")
RELALT_TYPED_NAME(OptIndices, "typing.Iterable[typing.SupportsIndex] | None")
RELALT_TYPED_NAME(Bool, "bool")
RELALT_TYPED_NAME(OptBool, "bool | None")
RELALT_TYPED_NAME(Str, "str")
RELALT_TYPED_NAME(Strs, "list[str] | tuple[str, ...]")
RELALT_TYPED_NAME(Image, "numpy.typing.NDArray[numpy.uint8]")
RELALT_TYPED_NAME(OptImage, "numpy.typing.NDArray[numpy.uint8] | None")
RELALT_TYPED_NAME(Images, "typing.Sequence[numpy.typing.NDArray[numpy.uint8]]")
RELALT_TYPED_NAME(Estimate, "relalt._core.EstimateWithCovariance")
RELALT_TYPED_NAME(ArrayLikeOrEstimate, "numpy.typing.ArrayLike | relalt._core.EstimateWithCovariance")
RELALT_TYPED_NAME(OptTrackerOptions, "relalt._core.TrackerOptions | None")
RELALT_TYPED_NAME(IntrinsicsArg, "relalt._core.Intrinsics")
RELALT_TYPED_NAME(OptMarkerPad, "relalt._core.MarkerPad | None")
RELALT_TYPED_NAME(OptF64, "numpy.typing.NDArray[numpy.float64] | None")
RELALT_TYPED_NAME(F64, "numpy.typing.NDArray[numpy.float64]")
RELALT_TYPED_NAME(ArrayDict, "dict[str, numpy.ndarray]")
RELALT_TYPED_NAME(OptionsDict, "dict[str, float | int | bool | str]")
RELALT_TYPED_NAME(OpenCVInfo, "dict[str, str | bool | list[str]]")
RELALT_TYPED_NAME(SheetAndLayout, "tuple[numpy.typing.NDArray[numpy.uint8], dict[str, tuple[int, int, int, int] | "
                                  "float | list[tuple[tuple[int, int, int, int], ...]]]]")
RELALT_TYPED_NAME(PointStates, "tuple[relalt._core.PointState, ...]")
#undef RELALT_TYPED_NAME
}  // namespace pybind11::detail

#include "common.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <string_view>

namespace relalt::bind {

std::string shape_str(const py::array& a) {
  std::ostringstream os;
  os << "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) os << (i ? ", " : "") << a.shape(i);
  if (a.ndim() == 1) os << ",";
  os << ")";
  return os.str();
}

DArray as_array(py::handle obj, const char* name) {
  // Fast path: already a C-contiguous float64 ndarray (exactly ndarray, not a subclass), which
  // the general path below would return as it is.
  if (obj && Py_TYPE(obj.ptr()) == py::detail::npy_api::get().PyArray_Type_ && DArray::check_(obj))
    return py::reinterpret_borrow<DArray>(obj);
  if (obj.is_none()) throw py::type_error(std::string(name) + " must be a numeric array, not None");
  if (py::isinstance<py::str>(obj) || py::isinstance<py::bytes>(obj))
    throw py::type_error(std::string(name) + " must be a numeric array, not a string");
  // A masked array's mask would be dropped silently, its masked values read as data.
  static const py::handle masked = py::object(py::module_::import("numpy.ma").attr("MaskedArray")).release();
  if (PyObject_IsInstance(obj.ptr(), masked.ptr()) == 1)
    throw py::type_error(std::string(name) +
                         " must not be a masked array (its mask would be ignored); use .filled(np.nan) or "
                         ".compressed()");
  // Only bool, integer and real dtypes convert; complex, object, string, datetime do not.
  // Any layout is accepted and read correctly: non-contiguous, Fortran-ordered, negative or zero
  // strides and non-native byte order are copied to a C-contiguous float64 array first.
  py::array arr = py::array::ensure(obj);
  if (!arr) {
    PyErr_Clear();
    throw py::type_error(std::string(name) + " must be a numeric array");
  }
  const char kind = arr.dtype().kind();
  if (kind != 'b' && kind != 'i' && kind != 'u' && kind != 'f')
    throw py::type_error(std::string(name) + " must be a real numeric array, got dtype " +
                         std::string(py::str(arr.dtype())));
  DArray d = DArray::ensure(arr);
  if (!d) {
    PyErr_Clear();
    throw py::type_error(std::string(name) + " could not be converted to float64");
  }
  return d;
}

void check_shape(const DArray& a, const char* name, std::initializer_list<py::ssize_t> shape) {
  bool ok = a.ndim() == static_cast<py::ssize_t>(shape.size());
  py::ssize_t i = 0;
  for (auto it = shape.begin(); ok && it != shape.end(); ++it, ++i)
    if (*it >= 0 && a.shape(i) != *it) ok = false;
  if (ok) return;
  std::ostringstream os;
  os << name << " must have shape (";
  i = 0;
  for (auto s : shape) os << (i++ ? ", " : "") << (s < 0 ? std::string("N") : std::to_string(s));
  if (shape.size() == 1) os << ",";
  os << "), got " << shape_str(a);
  throw py::value_error(os.str());
}

void shape_error(const DArray& a, const char* name, const char* expected) {
  throw py::value_error(std::string(name) + " must have shape " + expected + ", got " + shape_str(a));
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

bool nonzero(const Vec3& v) { return (v.array() != 0.0).any(); }

void parse_arguments(const char* fn, const char* const* names, std::size_t n, std::size_t max_positional,
                     std::size_t required, const py::args& args, const py::kwargs& kwargs, py::handle* out) {
  const std::size_t np = args.size();
  if (np > max_positional)
    throw py::type_error(std::string(fn) + "() takes at most " + std::to_string(max_positional) +
                         " positional arguments (" + std::to_string(np) + " given)");
  for (std::size_t i = 0; i < n; ++i) out[i] = i < np ? args[i] : py::handle();
  for (const auto& item : kwargs) {
    Py_ssize_t len = 0;
    const char* key = PyUnicode_AsUTF8AndSize(item.first.ptr(), &len);
    if (!key) throw py::error_already_set();
    const std::string_view k(key, static_cast<std::size_t>(len));
    std::size_t i = 0;
    while (i < n && k != names[i]) ++i;
    if (i == n)
      throw py::type_error(std::string(fn) + "() got an unexpected keyword argument '" + std::string(k) + "'");
    if (out[i])
      throw py::type_error(std::string(fn) + "() got multiple values for argument '" + std::string(k) + "'");
    out[i] = item.second;
  }
  for (std::size_t i = 0; i < required; ++i)
    if (!out[i])
      throw py::type_error(std::string(fn) + "() missing required argument '" + names[i] + "'");
}

const Intrinsics& intrinsics_arg(py::handle obj, const char* name) {
  if (!py::isinstance<Intrinsics>(obj))
    throw py::type_error(std::string(name) + " must be a relalt.Intrinsics, got " +
                         std::string(py::str(py::type::handle_of(obj).attr("__name__"))));
  return obj.cast<const Intrinsics&>();
}

void check_finite(const DArray& a, const char* name) {
  const double* p = a.data();
  for (py::ssize_t i = 0; i < a.size(); ++i)
    if (!std::isfinite(p[i])) throw py::value_error(std::string(name) + " contains NaN or Inf");
}

double finite_scalar(py::handle obj, const char* name) {
  if (py::isinstance<py::str>(obj) || obj.is_none() || !PyNumber_Check(obj.ptr()) ||
      PyComplex_Check(obj.ptr()))
    throw py::type_error(std::string(name) + " must be a real number, got " +
                         std::string(py::str(py::type::of(obj).attr("__name__"))));
  const double v = PyFloat_AsDouble(obj.ptr());
  if (v == -1.0 && PyErr_Occurred()) {
    const bool overflow = PyErr_ExceptionMatches(PyExc_OverflowError);
    PyErr_Clear();
    if (overflow) throw py::value_error(std::string(name) + " must be finite, got a number beyond the float64 range");
    throw py::type_error(std::string(name) + " must be a real number");
  }
  if (!std::isfinite(v)) throw py::value_error(std::string(name) + " must be finite, got " + num(v));
  return v;
}

namespace {

/// A tuple or list of exactly n Python floats or ints (within int64, as numpy converts them),
/// all finite: read without building an array. False (and nothing raised) for anything else,
/// which then takes the general path and its error messages.
bool read_sequence(py::handle obj, Py_ssize_t n, double* out) {
  PyObject* o = obj.ptr();
  if (!(PyTuple_CheckExact(o) || PyList_CheckExact(o)) || PySequence_Fast_GET_SIZE(o) != n) return false;
  PyObject** items = PySequence_Fast_ITEMS(o);
  for (Py_ssize_t i = 0; i < n; ++i) {
    PyObject* it = items[i];
    double v;
    if (PyFloat_CheckExact(it)) {
      v = PyFloat_AS_DOUBLE(it);
    } else if (PyLong_CheckExact(it)) {
      int overflow = 0;
      const long long ll = PyLong_AsLongLongAndOverflow(it, &overflow);
      if (overflow || (ll == -1 && PyErr_Occurred())) {
        PyErr_Clear();
        return false;
      }
      v = static_cast<double>(ll);
    } else {
      return false;
    }
    if (!std::isfinite(v)) return false;
    out[i] = v;
  }
  return true;
}

template <int R, int C>
Eigen::Matrix<double, R, C> fixed(py::handle obj, const char* name) {
  if (C == 1) {  // vectors: the (0, 0, 0)-style defaults and user tuples
    Eigen::Matrix<double, R, C> m;
    if (read_sequence(obj, R, m.data())) return m;
  }
  const DArray a = as_array(obj, name);
  if (C == 1) check_shape(a, name, {R});
  else check_shape(a, name, {R, C});
  check_finite(a, name);
  Eigen::Matrix<double, R, C> m;
  for (int i = 0; i < R; ++i)
    for (int j = 0; j < C; ++j) m(i, j) = a.data()[i * C + j];
  return m;
}
}  // namespace

Vec2 vec2(py::handle obj, const char* name) { return fixed<2, 1>(obj, name); }
Vec3 vec3(py::handle obj, const char* name) { return fixed<3, 1>(obj, name); }
Mat3 mat3(py::handle obj, const char* name) { return fixed<3, 3>(obj, name); }

Mount parse_mount(const std::string& mount) {
  if (mount == "opencv") return Mount::opencv;
  if (mount == "paper") return Mount::paper;
  throw py::value_error("mount must be 'opencv' or 'paper', got '" + mount + "'");
}

Mat3 rotation(py::handle obj, const char* name, double tol) {
  const Mat3 R = mat3(obj, name);
  if (!is_rotation(R, tol)) {
    std::ostringstream os;
    os << name << " is not a rotation matrix: need R·Rᵀ = I within " << tol << " and det R = +1 (det "
       << R.determinant() << ")";
    throw py::value_error(os.str());
  }
  return R;
}

void raise_status(Status s, const char* context, const char* range_args) {
  std::string msg = std::string(context) + ": " + describe(s) + " (" + to_string(s) + ")";
  if (s == Status::non_finite_input && range_args)
    msg = std::string(context) + ": the inputs are finite but out of range, a result would overflow or underflow; "
          "check the magnitudes of " + range_args + " (" + to_string(s) + ")";
  switch (s) {
    case Status::undistort_failed:
    case Status::behind_camera:
    case Status::ray_above_horizon:
    case Status::coincident_points:
    case Status::singular:
    case Status::inconsistent_shape: {
      py::object cls = py::module_::import("relalt._errors").attr("GeometryError");
      py::object exc = cls(py::cast(s), msg);
      PyErr_SetObject(cls.ptr(), exc.ptr());
      throw py::error_already_set();
    }
    default:
      throw py::value_error(msg);
  }
}

}  // namespace relalt::bind

#include "image.hpp"

#include <string>

namespace relalt::bind {

cv::Mat image_view(py::handle obj, const char* name, py::array* keep) {
  if (!py::isinstance<py::array>(obj))
    throw py::type_error(std::string(name) + " must be a numpy uint8 array, got " +
                         std::string(py::str(py::type::handle_of(obj).attr("__name__"))));
  py::array a = py::reinterpret_borrow<py::array>(obj);
  if (!a.dtype().is(py::dtype::of<std::uint8_t>()))
    throw py::type_error(std::string(name) + " must have dtype uint8, got " + std::string(py::str(a.dtype())));
  const int nd = static_cast<int>(a.ndim());
  const bool grey = nd == 2 || (nd == 3 && a.shape(2) == 1);
  if (!(grey || (nd == 3 && a.shape(2) == 3)))
    throw py::value_error(std::string(name) + " must have shape (H, W), (H, W, 1) or (H, W, 3) (BGR), got " +
                          shape_str(a));
  if (a.shape(0) == 0 || a.shape(1) == 0) throw py::value_error(std::string(name) + " is empty, shape " + shape_str(a));
  const py::ssize_t cn = grey ? 1 : 3;
  // (The stride of a size-1 channel axis is irrelevant: numpy makes it 0 for arr[:, :, None].)
  const bool packed = a.strides(1) == cn && (nd == 2 || grey || a.strides(2) == 1) && a.strides(0) >= a.shape(1) * cn;
  if (!packed)
    throw py::value_error(std::string(name) +
                          ": pixels within a row must be contiguous (no column step or negative strides); "
                          "pass np.ascontiguousarray(" + name + ")");
  if (a.shape(0) > (1 << 30) || a.shape(1) > (1 << 30)) throw py::value_error(std::string(name) + " is too large");
  *keep = a;
  return cv::Mat(static_cast<int>(a.shape(0)), static_cast<int>(a.shape(1)), grey ? CV_8UC1 : CV_8UC3,
                 const_cast<void*>(a.data()), static_cast<size_t>(a.strides(0)));
}

}  // namespace relalt::bind

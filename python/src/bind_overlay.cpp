// Bindings of the overlay part (relalt/overlay.hpp): draw_frame, zoom_crop, contact_sheet,
// OverlayWriter, status_text, write_image. Used by relalt.plots (the CLI's contact sheet and
// overlay video), so the pictures need neither cv2 nor matplotlib.
//
// Images in as in bind_tracker.cpp (numpy uint8 (H, W), (H, W, 1) or (H, W, 3) BGR, not copied);
// pictures out as new uint8 (H, W, 3) BGR arrays.
#include <pybind11/stl.h>

#include <cctype>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "common.hpp"
#include "image.hpp"
#include "relalt/overlay.hpp"

namespace relalt::bind {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

py::array_t<std::uint8_t> picture(const cv::Mat& m) {
  py::array_t<std::uint8_t> a({m.rows, m.cols, 3});
  for (int r = 0; r < m.rows; ++r)
    std::memcpy(a.mutable_data(r, 0, 0), m.ptr(r), static_cast<std::size_t>(m.cols) * 3);
  return a;
}

/// A real number; NaN allowed (it means "not known": not drawn), ±Inf not.
double real_or_nan(py::handle obj, const char* name) {
  const DArray a = as_array(obj, name);
  if (a.ndim() != 0) throw py::type_error(std::string(name) + " must be a number, got shape " + shape_str(a));
  const double x = *a.data();
  if (std::isinf(x)) throw py::value_error(std::string(name) + " must be finite or NaN, got " + num(x));
  return x;
}

int integer(py::handle obj, const char* name, int lo, int hi) {
  // Python ints and numpy integers (__index__); not bool, not float.
  PyObject* idx = PyBool_Check(obj.ptr()) ? nullptr : PyNumber_Index(obj.ptr());
  if (idx == nullptr) {
    PyErr_Clear();
    throw py::type_error(std::string(name) + " must be an integer, got " +
                         std::string(py::str(py::type::handle_of(obj).attr("__name__"))));
  }
  int overflow = 0;
  const long long v = PyLong_AsLongLongAndOverflow(idx, &overflow);
  Py_DECREF(idx);
  if (overflow != 0 || v < lo || v > hi)
    throw py::value_error(std::string(name) + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                          "], got " + std::string(py::str(obj)));
  return static_cast<int>(v);
}

std::string text(py::handle obj, const char* name) {
  if (!py::isinstance<py::str>(obj))
    throw py::type_error(std::string(name) + " must be a str, got " +
                         std::string(py::str(py::type::handle_of(obj).attr("__name__"))));
  return obj.cast<std::string>();
}

/// A list or tuple of str (a str itself is not taken for a sequence of characters).
std::vector<std::string> texts(py::handle obj, const char* name) {
  if (!(py::isinstance<py::list>(obj) || py::isinstance<py::tuple>(obj)))
    throw py::type_error(std::string(name) + " must be a list or tuple of str, got " +
                         std::string(py::str(py::type::handle_of(obj).attr("__name__"))));
  std::vector<std::string> out;
  for (py::handle x : obj) {
    if (!py::isinstance<py::str>(x)) throw py::type_error(std::string(name) + " must hold only str");
    out.push_back(x.cast<std::string>());
  }
  return out;
}

PointState state_value(double v, const char* name) {
  if (v == 0.0) return PointState::tracking;
  if (v == 1.0) return PointState::lost;
  if (v == 2.0) return PointState::reacquired;
  throw py::value_error(std::string(name) + " must hold PointState values (0 tracking, 1 lost, 2 reacquired), got " +
                        num(v));
}

/// Positions may be NaN (not drawn); ±Inf is an error.
void no_inf(const DArray& a, const char* name) {
  for (py::ssize_t i = 0; i < a.size(); ++i)
    if (std::isinf(a.data()[i])) throw py::value_error(std::string(name) + " must be finite or NaN");
}

std::array<cv::Point2d, 2> clicks_arg(py::handle obj) {
  std::array<cv::Point2d, 2> c{{{kNaN, kNaN}, {kNaN, kNaN}}};
  if (obj.is_none()) return c;
  const DArray a = as_array(obj, "clicks");
  check_shape(a, "clicks", {2, 2});
  check_finite(a, "clicks");
  for (std::size_t i = 0; i < 2; ++i) c[i] = {a.at(i, 0), a.at(i, 1)};
  return c;
}

[[noreturn]] void raise_overlay(OverlayStatus s, const char* what) {
  if (s == OverlayStatus::internal_error) throw std::runtime_error(std::string(what) + ": OpenCV failed (out of memory?)");
  throw py::value_error(std::string(what) + ": " + to_string(s));
}

py::dict layout_dict(const ContactSheetLayout& l) {
  const auto rect = [](const cv::Rect& r) { return py::make_tuple(r.x, r.y, r.width, r.height); };
  py::list crops;
  for (const auto& c : l.crops) {
    py::tuple t(c.size());
    for (std::size_t j = 0; j < c.size(); ++j) t[j] = rect(c[j]);
    crops.append(t);
  }
  py::dict d;
  d["header"] = rect(l.header);
  d["header_scale"] = l.header_scale;
  d["crops"] = crops;
  return d;
}

/// P of points (…, P, 2) with P in [2, most] (two points, a known shape's corners; one frame's
/// picture: a pad's corners too).
py::ssize_t point_count(const DArray& p, py::ssize_t axis, int most = kMaxShapePoints) {
  if (p.ndim() != axis + 2 || p.shape(axis + 1) != 2 || p.shape(axis) < 2 || p.shape(axis) > most) {
    const std::string range = "P in [2, " + std::to_string(most) + "]";
    shape_error(p, "points", ((axis == 0 ? "(P, 2), " : "(N, P, 2), ") + range).c_str());
  }
  return p.shape(axis);
}

py::tuple colour(const cv::Scalar& c) { return py::make_tuple(int(c[0]), int(c[1]), int(c[2])); }

const char* output_name(OverlayOutput o) {
  switch (o) {
    case OverlayOutput::video: return "video";
    case OverlayOutput::png_folder: return "png_folder";
    case OverlayOutput::none: break;
  }
  return "none";
}

}  // namespace

void bind_overlay(py::module_& m) {
  py::dict colours;
  colours["click"] = colour(overlay_colour::click);
  colours["tracking"] = colour(overlay_colour::tracking);
  colours["reacquired"] = colour(overlay_colour::reacquired);
  colours["lost"] = colour(overlay_colour::lost);
  colours["segment"] = colour(overlay_colour::segment);
  colours["segment_no_estimate"] = colour(overlay_colour::segment_no_estimate);
  colours["outside"] = colour(overlay_colour::outside);
  m.attr("OVERLAY_COLOURS") = colours;

  m.def("status_text", [](const PipelineResult& r) { return status_text(r); }, py::arg("result"),
        "'ok', or the PipelineResult's status and why, e.g. 'point_lost: point 2 lost (not_found)'.");

  m.def("draw_frame", [](typed::Image image, typed::ArrayLike points, typed::ArrayLike states, typed::Float altitude,
                         typed::Float altitude_sigma, typed::Str status, typed::Int frame, typed::Float time,
                         typed::OptArrayLike clicks, typed::OptBool has_estimate, typed::Int outline) {
    py::array keep;
    const cv::Mat img = image_view(image, "image", &keep);
    const DArray p = as_array(points, "points");
    const py::ssize_t np = point_count(p, 0, kMaxAnnotationPoints);
    no_inf(p, "points");
    const DArray s = as_array(states, "states");
    check_shape(s, "states", {np});
    FrameAnnotation a;
    a.n_points = static_cast<int>(np);
    for (std::size_t i = 0; i < std::size_t(np); ++i) {
      a.points[i] = {p.at(i, 0), p.at(i, 1)};
      a.states[i] = state_value(s.at(i), "states");
    }
    a.altitude = real_or_nan(altitude, "altitude");
    a.altitude_sigma = real_or_nan(altitude_sigma, "altitude_sigma");
    if (!(has_estimate.is_none() || py::isinstance<py::bool_>(has_estimate)))
      throw py::type_error("has_estimate must be True, False or None (None: altitude is finite)");
    a.has_estimate = has_estimate.is_none() ? std::isfinite(a.altitude) : has_estimate.cast<bool>();
    a.status = text(status, "status");
    a.frame = integer(frame, "frame", -1, std::numeric_limits<int>::max());
    a.time = real_or_nan(time, "time");
    a.clicks = clicks_arg(clicks);
    a.outline = integer(outline, "outline", 0, kMaxAnnotationPoints);
    cv::Mat out;
    OverlayStatus st;
    {
      py::gil_scoped_release nogil;
      st = draw_frame(img, a, out);
    }
    if (st != OverlayStatus::ok) raise_overlay(st, "draw_frame");
    return picture(out);
  }, py::arg("image"), py::arg("points"), py::arg("states"), py::arg("altitude") = kNaN,
     py::arg("altitude_sigma") = kNaN, py::arg("status") = "", py::arg("frame") = -1, py::arg("time") = kNaN,
     py::arg("clicks") = py::none(), py::arg("has_estimate") = py::none(), py::arg("outline") = 0,
     "The image as BGR (H, W, 3) uint8 with both points (circles coloured by state: tracking green, "
     "reacquired orange, lost red), the segment between them, the clicks (magenta crosses, with the "
     "offset tracked - click beside each point) and a text box: frame, time, h +/- sigma or 'no "
     "estimate', the status, the states. points (P, 2) px, P = 2, or a known shape's P <= 8 (a marker's "
     "4 corners: all drawn, joined by a closed outline; NaN: not drawn); states (P,) PointState; outline: "
     "points per closed outline (a pad: 4, one per marker; 0: one through all).");

  m.def("zoom_crop", [](typed::Image image, typed::ArrayLike centre, typed::Int radius, typed::Int zoom) {
    py::array keep;
    const cv::Mat img = image_view(image, "image", &keep);
    const DArray c = as_array(centre, "centre");
    check_shape(c, "centre", {2});
    no_inf(c, "centre");
    const int r = integer(radius, "radius", 1, 512), z = integer(zoom, "zoom", 1, 32);
    cv::Mat out;
    const OverlayStatus st = zoom_crop(img, {c.at(0), c.at(1)}, r, z, out);
    if (st != OverlayStatus::ok) raise_overlay(st, "zoom_crop");
    return picture(out);
  }, py::arg("image"), py::arg("centre"), py::arg("radius"), py::arg("zoom"),
     "The (2*radius+1)^2 pixels around the pixel nearest to centre (u, v), magnified x zoom by nearest "
     "neighbour, as BGR uint8; pixels beyond the frame are OVERLAY_COLOURS['outside'].");

  m.def("contact_sheet", [](typed::Images images, typed::ArrayLike frames, typed::ArrayLike points,
                            typed::ArrayLike states,
                            typed::ArrayLike altitude, typed::ArrayLike altitude_sigma, typed::Strs status_list,
                            typed::OptArrayLike clicks, typed::OptArrayLike times, typed::Strs notes_list,
                            typed::Int columns, typed::Int crop_radius, typed::Int zoom, typed::Int max_header_width) {
    if (!(py::isinstance<py::list>(images) || py::isinstance<py::tuple>(images)))
      throw py::type_error("images must be a list or tuple of uint8 arrays, got " +
                           std::string(py::str(py::type::handle_of(images).attr("__name__"))));
    const py::sequence seq = py::reinterpret_borrow<py::sequence>(images);
    const std::size_t n = seq.size();
    if (n == 0) throw py::value_error("images must not be empty");
    std::vector<py::array> keep(n);
    std::vector<cv::Mat> mats(n);
    for (std::size_t i = 0; i < n; ++i) {
      const std::string name = "images[" + std::to_string(i) + "]";
      mats[i] = image_view(seq[i], name.c_str(), &keep[i]);
    }
    const std::vector<std::string> status = texts(status_list, "status");
    const std::vector<std::string> notes = texts(notes_list, "notes");
    const py::ssize_t N = static_cast<py::ssize_t>(n);
    const DArray f = as_array(frames, "frames");
    check_shape(f, "frames", {N});
    const DArray p = as_array(points, "points");
    if (p.ndim() != 3 || p.shape(0) != N) shape_error(p, "points", "(N, P, 2), N = len(images), P in [2, 32]");
    const py::ssize_t np = point_count(p, 1, kMaxAnnotationPoints);
    no_inf(p, "points");
    const DArray s = as_array(states, "states");
    check_shape(s, "states", {N, np});
    const DArray h = as_array(altitude, "altitude");
    check_shape(h, "altitude", {N});
    no_inf(h, "altitude");
    const DArray sh = as_array(altitude_sigma, "altitude_sigma");
    check_shape(sh, "altitude_sigma", {N});
    no_inf(sh, "altitude_sigma");
    if (status.size() != n)
      throw py::value_error("status must have one string per image (" + std::to_string(n) + "), got " +
                            std::to_string(status.size()));
    DArray t;
    if (!times.is_none()) {
      t = as_array(times, "times");
      check_shape(t, "times", {N});
      no_inf(t, "times");
    }
    std::vector<FrameAnnotation> ann(n);
    for (std::size_t i = 0; i < n; ++i) {
      const py::ssize_t k = static_cast<py::ssize_t>(i);
      FrameAnnotation& a = ann[i];
      const double fi = f.at(k);
      if (!(fi >= -1 && fi <= 2147483647.0 && fi == std::floor(fi)))
        throw py::value_error("frames must hold frame numbers (integers >= 0, -1: unknown), got " + num(fi));
      a.frame = static_cast<int>(fi);
      a.n_points = static_cast<int>(np);
      for (py::ssize_t j = 0; j < np; ++j) {
        a.points[static_cast<std::size_t>(j)] = {p.at(k, j, 0), p.at(k, j, 1)};
        a.states[static_cast<std::size_t>(j)] = state_value(s.at(k, j), "states");
      }
      a.altitude = h.at(k);
      a.altitude_sigma = sh.at(k);
      a.has_estimate = std::isfinite(a.altitude);
      a.status = status[i];
      if (!times.is_none()) a.time = t.at(k);
    }
    ann[0].clicks = clicks_arg(clicks);
    ContactSheetOptions o;
    o.columns = integer(columns, "columns", 1, 64);
    o.crop_radius = integer(crop_radius, "crop_radius", 1, 200);
    o.zoom = integer(zoom, "zoom", 1, 16);
    o.max_header_width = integer(max_header_width, "max_header_width", 64, 16384);
    cv::Mat out;
    ContactSheetLayout layout;
    OverlayStatus st;
    {
      py::gil_scoped_release nogil;
      st = contact_sheet(mats, ann, notes, o, out, &layout);
    }
    if (st != OverlayStatus::ok) raise_overlay(st, "contact_sheet");
    return typed::SheetAndLayout(py::make_tuple(picture(out), layout_dict(layout)));
  }, py::arg("images"), py::arg("frames"), py::arg("points"), py::arg("states"), py::arg("altitude"),
     py::arg("altitude_sigma"), py::arg("status"), py::arg("clicks") = py::none(), py::arg("times") = py::none(),
     py::arg("notes") = py::tuple(), py::arg("columns") = 4, py::arg("crop_radius") = 15,
     py::arg("zoom") = 4, py::arg("max_header_width") = 1280,
     "(sheet, layout): a contact sheet of N frames (images[0] is the first frame, drawn whole with "
     "the clicks (2, 2) and the click -> tracked offsets, a legend and notes), then one panel per "
     "frame with both points' crops x zoom (nearest neighbour) and frame, status, states, h, sigma. "
     "frames (N,), points (N, P, 2) (P = 2, a known shape's P <= 8, or a landing pad's P <= 32: a crop of each of the first 8), states (N, P), altitude and altitude_sigma (N,) (NaN: no "
     "estimate), status: N strings. layout: {'header': (x, y, w, h), 'header_scale': s, 'crops': "
     "[((x, y, w, h) of each point), ...]} in sheet pixels.");

  m.def("write_image", [](typed::Str path_obj, typed::Image image) {
    const std::string path = text(path_obj, "path");
    py::array keep;
    const cv::Mat img = image_view(image, "image", &keep);
    bool ok = false;
    try {
      py::gil_scoped_release nogil;
      // OpenCV's default PNG settings (level 1, RLE) make a contact sheet ~2.5x larger than zlib's best.
      std::string ext = path.size() >= 4 ? path.substr(path.size() - 4) : "";
      for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
      const std::vector<int> png = {cv::IMWRITE_PNG_COMPRESSION, 9, cv::IMWRITE_PNG_STRATEGY,
                                    cv::IMWRITE_PNG_STRATEGY_DEFAULT};
      ok = cv::imwrite(path, img, ext == ".png" ? png : std::vector<int>{});
    } catch (const cv::Exception& e) {
      throw py::value_error("cannot write " + path + ": " + e.err);
    }
    if (!ok) throw py::value_error("cannot write " + path);
  }, py::arg("path"), py::arg("image"),
     "Write a uint8 image (grey or BGR) to path; the format follows the extension (.png, .jpg, ...).");

  py::class_<OverlayWriter>(m, "OverlayWriter",
                            "Video of annotated frames (cv::VideoWriter) at a given frame rate: the first "
                            "codec of `codecs` that opens (mp4v -> <stem>.mp4, others -> <stem>.avi), else "
                            "PNG frames in the folder <stem>/ when png_fallback. ValueError when nothing "
                            "can be written.")
      .def(py::init([](typed::Str stem_obj, typed::Float fps, typed::ArrayLike size, typed::Strs codecs_list,
                       bool png_fallback) {
        const std::string stem = text(stem_obj, "stem");
        const std::vector<std::string> codecs = texts(codecs_list, "codecs");
        const double r = finite_scalar(fps, "fps");
        if (!(r > 0)) throw py::value_error("fps must be > 0, got " + num(r));
        const DArray s = as_array(size, "size");
        check_shape(s, "size", {2});
        check_finite(s, "size");
        if (!(s.at(0) >= 1 && s.at(1) >= 1 && s.at(0) <= 65536 && s.at(1) <= 65536 && s.at(0) == std::floor(s.at(0)) &&
              s.at(1) == std::floor(s.at(1))))
          throw py::value_error("size must be (width, height), whole numbers in [1, 65536]");
        for (const std::string& c : codecs)
          if (c.size() != 4) throw py::value_error("codecs: '" + c + "' is not a FourCC (4 characters)");
        if (stem.empty()) throw py::value_error("stem must not be empty");
        auto w = std::make_unique<OverlayWriter>();
        OverlayWriterOptions o;
        o.codecs = codecs;
        o.png_fallback = png_fallback;
        OverlayStatus st;
        {
          py::gil_scoped_release nogil;
          st = w->open(stem, r, cv::Size(static_cast<int>(s.at(0)), static_cast<int>(s.at(1))), o);
        }
        if (st == OverlayStatus::cannot_write)
          throw py::value_error("cannot write the overlay at " + stem + ": no codec opened" +
                                (png_fallback ? " and the PNG folder cannot be created" : ""));
        if (st != OverlayStatus::ok) raise_overlay(st, "OverlayWriter");
        return w;
      }), py::arg("stem"), py::arg("fps"), py::arg("size"),
          py::arg("codecs") = py::make_tuple("mp4v", "MJPG"), py::arg("png_fallback") = true)
      .def("write", [](OverlayWriter& w, typed::Image image) {
        py::array keep;
        const cv::Mat img = image_view(image, "image", &keep);
        OverlayStatus st;
        {
          py::gil_scoped_release nogil;
          st = w.write(img);
        }
        if (st == OverlayStatus::frame_size_changed)
          throw py::value_error("image: the overlay's frames are " + std::to_string(img.cols) + "x" +
                                std::to_string(img.rows) + ", not the size given to OverlayWriter, shape " +
                                shape_str(keep));
        if (st == OverlayStatus::not_open) throw std::runtime_error("write: the OverlayWriter is closed");
        if (st != OverlayStatus::ok) raise_overlay(st, "write");
      }, py::arg("image"), "Append one frame (uint8 grey or BGR, the size given).")
      .def("close", [](OverlayWriter& w) {
        py::gil_scoped_release nogil;
        w.close();
      }, "Finish the file (also done when the object is deleted).")
      .def_property_readonly("path", &OverlayWriter::path, "the video file or PNG folder written")
      .def_property_readonly("codec", &OverlayWriter::codec, "the FourCC used, or 'png'")
      .def_property_readonly("output", [](const OverlayWriter& w) { return output_name(w.output()); },
                             "'video' or 'png_folder'")
      .def_property_readonly("frames", &OverlayWriter::frames, "frames written");
}

}  // namespace relalt::bind

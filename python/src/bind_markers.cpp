// Bindings of the markers part: relalt.detect_markers, MarkerDetection, find_marker, the pad search
// (find_pad, PadTracker), marker_bitmap and the dictionary names (relalt::markers, OpenCV's aruco).
#include <pybind11/stl.h>

#include <limits>
#include <sstream>
#include <string>

#include "common.hpp"
#include "pad_arg.hpp"
#include "image.hpp"
#include "relalt/markers.hpp"

namespace relalt::bind {

namespace {

std::string str_arg(py::handle v, const char* name) {
  if (!py::isinstance<py::str>(v)) throw py::type_error(std::string(name) + " must be a str");
  return v.cast<std::string>();
}

bool bool_arg(py::handle v, const char* name) {
  if (!py::isinstance<py::bool_>(v) && !py::isinstance(v, py::module_::import("numpy").attr("bool_")))
    throw py::type_error(std::string(name) + " must be a bool");
  return v.cast<bool>();
}

int int_arg(py::handle v, const char* name) {
  if (py::isinstance<py::bool_>(v) || !py::hasattr(v, "__index__"))
    throw py::type_error(std::string(name) + " must be an int");
  const long long x = v.attr("__index__")().cast<long long>();
  if (x < -(1LL << 30) || x > (1LL << 30)) throw py::value_error(std::string(name) + " is out of range");
  return static_cast<int>(x);
}

CornerRefinement refinement_arg(py::handle v) {
  const std::string s = str_arg(v, "refinement");
  for (CornerRefinement r : {CornerRefinement::none, CornerRefinement::subpix, CornerRefinement::contour,
                             CornerRefinement::apriltag})
    if (s == to_string(r)) return r;
  throw py::value_error("refinement must be 'none', 'subpix', 'contour' or 'apriltag', got '" + s + "'");
}

py::array_t<double> corners_array(const Marker& m) {
  py::array_t<double> a({py::ssize_t(4), py::ssize_t(2)});
  auto v = a.mutable_unchecked<2>();
  for (py::ssize_t k = 0; k < 4; ++k) {
    v(k, 0) = m.corners[std::size_t(k)].x();
    v(k, 1) = m.corners[std::size_t(k)].y();
  }
  return a;
}


}  // namespace

std::string dictionary_arg(py::handle v) {
  const std::string d = str_arg(v, "dictionary");
  if (marker_dictionary_size(d) == 0) {
    std::string known;
    for (const std::string& n : marker_dictionaries()) known += (known.empty() ? "" : ", ") + n;
    throw py::value_error("dictionary '" + d + "' is not a marker dictionary (known: " + known + ")");
  }
  return d;
}

/// `predicted` (None, or `n` points (u, v) in an array of `shape`) into out[0..n); false for None.
/// `finite`: every point must be finite (a pad's may be NaN: no prediction for that marker).
bool predicted_points(py::handle predicted, std::initializer_list<py::ssize_t> shape, int n, bool finite, Vec2* out) {
  if (predicted.is_none()) return false;
  const DArray p = as_array(predicted, "predicted");
  check_shape(p, "predicted", shape);
  for (int i = 0; i < n; ++i) {
    out[i] = Vec2(p.data()[2 * i], p.data()[2 * i + 1]);
    if (finite && !out[i].allFinite()) throw py::value_error("predicted must be finite (or None)");
  }
  return true;
}

void check_pad_ids(const MarkerPad& pad, const std::string& dict) {
  const int n = marker_dictionary_size(dict);
  for (int i = 0; i < pad.n_markers; ++i)
    if (pad.markers[std::size_t(i)].id >= n)
      throw py::value_error("pad: marker id " + std::to_string(pad.markers[std::size_t(i)].id) + " is not in " + dict +
                            " (0.." + std::to_string(n - 1) + ")");
}

PadSearchOptions pad_options(py::handle min_side, py::handle edge_px) {
  PadSearchOptions o;
  o.min_side = finite_scalar(min_side, "min_side");
  o.edge_px = finite_scalar(edge_px, "edge_px");
  if (const char* bad = describe_pad_search_options(o); *bad) throw py::value_error(bad);
  return o;
}

py::array_t<double> pad_corners_array(const PadCorners& c, int n_markers, bool every_marker) {
  py::array_t<double> a({py::ssize_t(n_markers), py::ssize_t(4), py::ssize_t(2)});
  auto v = a.mutable_unchecked<3>();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int i = 0; i < n_markers; ++i)
    for (int k = 0; k < 4; ++k) {
      const bool ok = every_marker || c.found[std::size_t(i)];
      const Vec2 p = c.corners[std::size_t(i)][std::size_t(k)];
      v(i, k, 0) = ok ? p.x() : nan;
      v(i, k, 1) = ok ? p.y() : nan;
    }
  return a;
}

void bind_markers(py::module_& m) {
  py::class_<MarkerDetection>(m, "MarkerDetection",
                              "The markers of one dictionary found in an image (relalt.detect_markers).\n\n"
                              "Corners are the four outer corners of each marker's black border, (u, v) pixels "
                              "with the origin at the centre of the top-left pixel, clockwise in the image from "
                              "the top-left corner of the marker as printed. Markers are sorted by id.")
      .def_readonly("status", &MarkerDetection::status, "relalt.Status: ok, or marker_not_found when there is none")
      .def_readonly("message", &MarkerDetection::message, "empty when ok, else why not")
      .def_property_readonly("ids", [](const MarkerDetection& d) {
        py::array_t<std::int64_t> a(py::ssize_t(d.markers.size()));
        auto v = a.mutable_unchecked<1>();
        for (py::ssize_t i = 0; i < v.shape(0); ++i) v(i) = d.markers[std::size_t(i)].id;
        return a;
      }, "(n,) int64 marker ids")
      .def_property_readonly("corners", [](const MarkerDetection& d) {
        py::array_t<double> a({py::ssize_t(d.markers.size()), py::ssize_t(4), py::ssize_t(2)});
        auto v = a.mutable_unchecked<3>();
        for (py::ssize_t i = 0; i < v.shape(0); ++i)
          for (py::ssize_t k = 0; k < 4; ++k) {
            v(i, k, 0) = d.markers[std::size_t(i)].corners[std::size_t(k)].x();
            v(i, k, 1) = d.markers[std::size_t(i)].corners[std::size_t(k)].y();
          }
        return a;
      }, "(n, 4, 2) float64 corners (u, v) [px]")
      .def_property_readonly("refinements", [](const MarkerDetection& d) {
        std::vector<std::string> r;
        for (const Marker& x : d.markers) r.emplace_back(to_string(x.refinement));
        return r;
      }, "the refinement that gave each marker's corners ('apriltag', or 'contour' from the fallback pass)")
      .def("find", [](const MarkerDetection& d, typed::Int id) -> typed::OptF64 {
        const Marker* x = d.find(int_arg(id, "id"));
        return typed::OptF64(x == nullptr ? py::object(py::none()) : py::object(corners_array(*x)));
      }, py::arg("id"), "(4, 2) corners of the first marker with this id, or None")
      .def("__len__", [](const MarkerDetection& d) { return d.markers.size(); })
      .def("__repr__", [](const MarkerDetection& d) {
        std::ostringstream os;
        os << "MarkerDetection(" << to_string(d.status) << ", ids=[";
        for (std::size_t i = 0; i < d.markers.size(); ++i) os << (i ? ", " : "") << d.markers[i].id;
        os << "])";
        return os.str();
      });

  m.def("detect_markers", [](typed::Image image, typed::Str dictionary, typed::Str refinement,
                             typed::Bool contour_fallback, typed::Int subpix_window, typed::Float min_side,
                             typed::Bool detect_inverted, typed::Bool aruco3, typed::Float apriltag_decimate) {
    py::array keep;
    const cv::Mat frame = image_view(image, "image", &keep);
    const std::string dict = dictionary_arg(dictionary);
    MarkerOptions o;
    o.refinement = refinement_arg(refinement);
    o.contour_fallback = bool_arg(contour_fallback, "contour_fallback");
    o.subpix_window = int_arg(subpix_window, "subpix_window");
    o.min_side = finite_scalar(min_side, "min_side");
    o.detect_inverted = bool_arg(detect_inverted, "detect_inverted");
    o.aruco3 = bool_arg(aruco3, "aruco3");
    o.apriltag_decimate = finite_scalar(apriltag_decimate, "apriltag_decimate");
    if (const char* bad = describe_marker_options(o); *bad) throw py::value_error(bad);
    MarkerDetection d;
    {
      py::gil_scoped_release nogil;
      d = detect_markers(frame, dict, o);
    }
    // The arguments were checked above: any other status is a failure inside OpenCV.
    if (d.status != Status::ok && d.status != Status::marker_not_found) throw py::value_error(d.message);
    return d;
  }, py::arg("image"), py::arg("dictionary") = "apriltag_36h11", py::kw_only(), py::arg("refinement") = "apriltag",
  py::arg("contour_fallback") = true, py::arg("subpix_window") = 5, py::arg("min_side") = 10.0,
  py::arg("detect_inverted") = false, py::arg("aruco3") = false, py::arg("apriltag_decimate") = 1.0,
  "ArUco / AprilTag markers of `dictionary` in a uint8 image ((H, W) grey or (H, W, 3) BGR): a\n"
  "MarkerDetection with ids (n,), corners (n, 4, 2) float64 and find(id). No marker is not an error\n"
  "(status marker_not_found, n = 0); bad arguments raise TypeError/ValueError naming them.\n\n"
  "refinement: 'apriltag' (default, the most accurate: 0.17 px mean on ViSP's AprilTag photo, shifted\n"
  "to the pixel-centre convention), 'contour', 'subpix' or 'none'; contour_fallback: with 'apriltag',\n"
  "a contour pass when apriltag finds nothing (it misses markers under ~25 px); subpix_window: half\n"
  "window [px] of 'subpix'; min_side: smallest marker side looked for [px]; detect_inverted: also\n"
  "white-on-black markers; aruco3: OpenCV's ArUco3 candidate search (not with 'apriltag');\n"
  "apriltag_decimate: 'apriltag' finds quads on the image decimated by this [1, 8]. See docs/markers.md\n"
  "for the measured accuracy and cost of each.");

  py::class_<MarkerFind>(m, "MarkerFind", "One marker looked for by relalt.find_marker.")
      .def_readonly("status", &MarkerFind::status, "relalt.Status: ok, or marker_not_found")
      .def_readonly("message", &MarkerFind::message, "empty when ok, else why not")
      .def_property_readonly("found", [](const MarkerFind& f) { return f.status == Status::ok; })
      .def_property_readonly("corners", [](const MarkerFind& f) -> typed::OptF64 {
        if (f.status != Status::ok) return typed::OptF64(py::none());
        return typed::OptF64(corners_array(f.marker));
      }, "(4, 2) float64 corners (u, v) [px], or None when not found")
      .def_property_readonly("search", [](const MarkerFind& f) { return std::string(to_string(f.search)); },
                             "'window', 'full_frame' or 'none'")
      .def_property_readonly("refinement", [](const MarkerFind& f) { return std::string(to_string(f.marker.refinement)); })
      .def("__repr__", [](const MarkerFind& f) {
        return "MarkerFind(" + std::string(to_string(f.status)) + ", search=" + to_string(f.search) + ")";
      });

  m.def("find_marker", [](typed::Image image, typed::Str dictionary, typed::Int id, typed::OptArrayLike predicted,
                          typed::Str refinement, typed::Float margin, typed::Float margin_px, typed::Float window_side,
                          typed::Float refine_cell_fraction, typed::Float refine_min_side,
                          typed::Int full_frame_max_side, typed::Bool full_frame_aruco3,
                          typed::Str large_refinement, typed::Float large_side, typed::Bool full_frame_apriltag_library,
                          typed::Float full_frame_apriltag_decimate, typed::Int full_frame_apriltag_min_contrast,
                          typed::Int full_frame_apriltag_first_contrast) {
    py::array keep;
    const cv::Mat frame = image_view(image, "image", &keep);
    const std::string dict = dictionary_arg(dictionary);
    const int i = int_arg(id, "id");
    const int n = marker_dictionary_size(dict);
    if (i < 0 || i >= n)
      throw py::value_error("id must be in [0, " + std::to_string(n) + ") for " + dict + ", got " + std::to_string(i));
    std::array<Vec2, 4> pred;
    const bool have = predicted_points(predicted, {4, 2}, 4, true, pred.data());
    MarkerSearchOptions o;
    o.detect.refinement = refinement_arg(refinement);
    o.margin = finite_scalar(margin, "margin");
    o.margin_px = finite_scalar(margin_px, "margin_px");
    o.window_side = finite_scalar(window_side, "window_side");
    o.refine_cell_fraction = finite_scalar(refine_cell_fraction, "refine_cell_fraction");
    o.refine_min_side = finite_scalar(refine_min_side, "refine_min_side");
    o.full_frame_max_side = int_arg(full_frame_max_side, "full_frame_max_side");
    o.full_frame.aruco3 = bool_arg(full_frame_aruco3, "full_frame_aruco3");
    o.large.refinement = refinement_arg(large_refinement);
    o.large_side = finite_scalar(large_side, "large_side");
    o.full_frame_apriltag_library = bool_arg(full_frame_apriltag_library, "full_frame_apriltag_library");
    o.full_frame_apriltag_decimate = finite_scalar(full_frame_apriltag_decimate, "full_frame_apriltag_decimate");
    o.full_frame_apriltag_min_contrast = int_arg(full_frame_apriltag_min_contrast, "full_frame_apriltag_min_contrast");
    o.full_frame_apriltag_first_contrast = int_arg(full_frame_apriltag_first_contrast, "full_frame_apriltag_first_contrast");
    if (const char* bad = describe_marker_search_options(o); *bad) throw py::value_error(bad);
    MarkerFind f;
    {
      py::gil_scoped_release nogil;
      f = find_marker(frame, dict, i, have ? pred.data() : nullptr, o);
    }
    if (f.status != Status::ok && f.status != Status::marker_not_found) throw py::value_error(f.message);
    return f;
  }, py::arg("image"), py::arg("dictionary"), py::arg("id"), py::arg("predicted") = py::none(), py::kw_only(),
  py::arg("refinement") = "apriltag", py::arg("margin") = MarkerSearchOptions{}.margin,
  py::arg("margin_px") = MarkerSearchOptions{}.margin_px, py::arg("window_side") = MarkerSearchOptions{}.window_side,
  py::arg("refine_cell_fraction") = MarkerSearchOptions{}.refine_cell_fraction,
  py::arg("refine_min_side") = MarkerSearchOptions{}.refine_min_side,
  py::arg("full_frame_max_side") = MarkerSearchOptions{}.full_frame_max_side,
  py::arg("full_frame_aruco3") = MarkerSearchOptions{}.full_frame.aruco3,
  py::arg("large_refinement") = to_string(MarkerSearchOptions{}.large.refinement),
  py::arg("large_side") = MarkerSearchOptions{}.large_side,
  py::arg("full_frame_apriltag_library") = MarkerSearchOptions{}.full_frame_apriltag_library,
  py::arg("full_frame_apriltag_decimate") = MarkerSearchOptions{}.full_frame_apriltag_decimate,
  py::arg("full_frame_apriltag_min_contrast") = MarkerSearchOptions{}.full_frame_apriltag_min_contrast,
  py::arg("full_frame_apriltag_first_contrast") = MarkerSearchOptions{}.full_frame_apriltag_first_contrast,
  "Marker `id` of `dictionary` in a uint8 image, looked for in a window around `predicted` ((4, 2)\n"
  "corners, e.g. the last ones moved by their motion; None: no prediction), then in the whole frame:\n"
  "an AprilTag family through the AprilTag 3 library when relalt has it (apriltag_library_version();\n"
  "full_frame_apriltag_library, its quad decimation full_frame_apriltag_decimate, 0 = from the frame's\n"
  "size, 1.5 or a whole number; regions of local contrast under full_frame_apriltag_first_contrast grey\n"
  "levels skipped, then under full_frame_apriltag_min_contrast when that found no marker `id`), else OpenCV's search (scaled so its larger side is at most full_frame_max_side, 0 = not\n"
  "scaled; ArUco3 candidate search with full_frame_aruco3), the corners then from a window search there. The window is the predicted\n"
  "bounding box grown by margin × side + margin_px, resampled so the marker is ~window_side px; when\n"
  "the corners are then refined at full resolution (the border's edges within ± refine_cell_fraction\n"
  "of a cell, lines fitted, their intersections) for markers of at least refine_min_side px.\n"
  "A marker predicted at least large_side px a side is detected in the window with large_refinement\n"
  "first (the classic search, 4x cheaper), `refinement` when that misses.\n"
  "A MarkerFind: found, corners (4, 2) or None, search ('window', 'full_frame', 'none').");

  m.def("marker_bitmap", [](typed::Str dictionary, typed::Int id) {
    const std::string dict = dictionary_arg(dictionary);
    const int i = int_arg(id, "id");
    const int n = marker_dictionary_size(dict);
    if (i < 0 || i >= n)
      throw py::value_error("id must be in [0, " + std::to_string(n) + ") for " + dict + ", got " + std::to_string(i));
    cv::Mat bits;
    if (marker_bitmap(dict, i, bits) != Status::ok) throw py::value_error("no bitmap for " + dict + " id " + std::to_string(i));
    py::array_t<std::uint8_t> a({py::ssize_t(bits.rows), py::ssize_t(bits.cols)});
    auto v = a.mutable_unchecked<2>();
    for (int r = 0; r < bits.rows; ++r)
      for (int c = 0; c < bits.cols; ++c) v(r, c) = bits.at<std::uint8_t>(r, c);
    return a;
  }, py::arg("dictionary"), py::arg("id"),
  "The cells of marker `id`: (n + 2, n + 2) uint8, 1 = white, 0 = black, row 0 the top of the print,\n"
  "the black border included (the sim's TargetSpec.marker_bits).");

  m.def("apriltag_library_version", [] { return std::string(apriltag_library_version()); },
        "The AprilTag 3 library's version relalt was built with (find_marker's full-frame search of\n"
        "AprilTag families), or '' when it was built without it (OpenCV's search is then used).");
  m.def("marker_dictionaries", &marker_dictionaries, "The dictionary names detect_markers takes.");
  m.def("marker_dictionary_size", [](typed::Str dictionary) { return marker_dictionary_size(dictionary_arg(dictionary)); },
        py::arg("dictionary"), "Number of markers (ids 0 .. n - 1) in a dictionary.");
  py::class_<PadFind>(m, "PadFind", "The markers of a pad found in one image (relalt.find_pad, PadTracker.find).")
      .def_readonly("status", &PadFind::status, "relalt.Status: ok (at least one found), or marker_not_found")
      .def_readonly("message", &PadFind::message, "empty when ok, else why not")
      .def_readonly("n_found", &PadFind::n_found)
      .def_property_readonly("found", [](const PadFind& f) {
        std::vector<bool> v;
        for (int i = 0; i < f.n_markers; ++i) v.push_back(f.corners.found[std::size_t(i)]);
        return v;
      }, "per marker of the pad: found in this image")
      .def_property_readonly("corners", [](const PadFind& f) { return pad_corners_array(f.corners, f.n_markers); },
           "(n_markers, 4, 2) float64 corners (u, v) [px] of each marker, NaN where not found (estimate_pad's input)")
      .def_property_readonly("projected", [](const PadFind& f) {
        PadCorners p;
        p.corners = f.projected;
        return pad_corners_array(p, f.n_markers, true);
      },
           "(n_markers, 4, 2) where the pad's homography from the found corners puts every marker (NaN: none found)")
      .def_property_readonly("search", [](const PadFind& f) {
        std::vector<std::string> v;
        for (int i = 0; i < f.n_markers; ++i) v.emplace_back(to_string(f.search[std::size_t(i)]));
        return v;
      }, "per marker of the pad: 'window', 'full_frame' or 'none'")
      .def("__repr__", [](const PadFind& f) {
        return "PadFind(" + std::string(to_string(f.status)) + ", n_found=" + std::to_string(f.n_found) + ")";
      });

  m.def("find_pad", [](typed::Image image, typed::Str dictionary, const MarkerPad& pad, typed::OptArrayLike predicted,
                       typed::Float min_side, typed::Float edge_px) {
    py::array keep;
    const cv::Mat frame = image_view(image, "image", &keep);
    const std::string dict = dictionary_arg(dictionary);
    check_pad_ids(pad, dict);
    std::array<Vec2, kMaxPadPoints> pred;
    const bool have = predicted_points(predicted, {pad.n_markers, 4, 2}, 4 * pad.n_markers, false, pred.data());
    const PadSearchOptions o = pad_options(min_side, edge_px);
    PadFind f;
    {
      py::gil_scoped_release nogil;
      f = find_pad(frame, dict, pad, have ? pred.data() : nullptr, o);
    }
    if (f.status != Status::ok && f.status != Status::marker_not_found) throw py::value_error(f.message);
    return f;
  }, py::arg("image"), py::arg("dictionary"), py::arg("pad"), py::arg("predicted") = py::none(), py::kw_only(),
  py::arg("min_side") = PadSearchOptions{}.min_side, py::arg("edge_px") = PadSearchOptions{}.edge_px,
  "The markers of `pad` (a MarkerPad) in a uint8 image: each marker predicted ((n_markers, 4, 2), NaN for\n"
  "none; None: no prediction) inside the image by edge_px and at least min_side px is window-searched\n"
  "(find_marker's window); when none is found, one full-frame search for all the pad's ids; then the\n"
  "markers not yet looked for, where the homography of the found corners puts them. A PadFind.");

  py::class_<PadTracker>(m, "PadTracker",
                         "find_pad() over a video: each image's prediction is the last projected corners moved "
                         "by their per-frame motion.")
      .def(py::init([](typed::Str dictionary, const MarkerPad& pad, typed::Float min_side, typed::Float edge_px) {
             const std::string dict = dictionary_arg(dictionary);
             check_pad_ids(pad, dict);
             return PadTracker(dict, pad, pad_options(min_side, edge_px));
           }), py::arg("dictionary"), py::arg("pad"), py::kw_only(),
           py::arg("min_side") = PadSearchOptions{}.min_side, py::arg("edge_px") = PadSearchOptions{}.edge_px)
      .def("find", [](PadTracker& t, typed::Image image) {
        py::array keep;
        const cv::Mat frame = image_view(image, "image", &keep);
        PadFind f;
        {
          py::gil_scoped_release nogil;
          f = t.find(frame);
        }
        if (f.status != Status::ok && f.status != Status::marker_not_found) throw py::value_error(f.message);
        return f;
      }, py::arg("image"), "the pad in the next image (a PadFind)")
      .def("reset", &PadTracker::reset)
      .def_property_readonly("pad", &PadTracker::pad)
      .def_property_readonly("dictionary", &PadTracker::dictionary);
}

}  // namespace relalt::bind

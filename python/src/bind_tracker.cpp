// Bindings of the tracker part: relalt.Tracker, TrackResult, TrackerOptions and their enums.
//
// Images are numpy uint8 arrays, (H, W) grey, (H, W, 1) grey or (H, W, 3) BGR, wrapped in a
// cv::Mat header without copying: any row stride works (a view such as frame[10:200, 30:300]),
// but pixels within a row must be packed (no column step, no negative strides).
#include <pybind11/native_enum.h>
#include <pybind11/stl.h>

#include <array>
#include <cmath>
#include <sstream>
#include <string>

#include "common.hpp"
#include "image.hpp"
#include "track_error.hpp"
#include "relalt/tracker.hpp"

namespace relalt::bind {

namespace {

using U8Array = py::array_t<std::uint8_t>;


// --- options from keyword arguments ----------------------------------------------------------

bool take_bool(py::handle v, const char* name) {
  if (!py::isinstance<py::bool_>(v) && !py::isinstance(v, py::module_::import("numpy").attr("bool_")))
    throw py::type_error(std::string(name) + " must be a bool");
  return v.cast<bool>();
}

int take_int(py::handle v, const char* name) {
  if (py::isinstance<py::bool_>(v) || !py::hasattr(v, "__index__"))
    throw py::type_error(std::string(name) + " must be an int");
  const long long x = v.attr("__index__")().cast<long long>();
  if (x < -(1LL << 30) || x > (1LL << 30)) throw py::value_error(std::string(name) + " is out of range");
  return static_cast<int>(x);
}

double take_double(py::handle v, const char* name) { return finite_scalar(v, name); }

/// refine= takes "none" / "corner" / "blob" or a relalt.Refine.
Refine take_refine(py::handle v, const char* name) {
  if (py::isinstance<py::str>(v)) {
    const std::string x = v.cast<std::string>();
    for (Refine r : {Refine::none, Refine::corner, Refine::blob})
      if (x == to_string(r)) return r;
    throw py::value_error(std::string(name) + " must be 'none', 'corner' or 'blob', got '" + x + "'");
  }
  if (py::isinstance(v, py::module_::import("relalt._core").attr("Refine"))) return v.cast<Refine>();
  throw py::type_error(std::string(name) + " must be 'none', 'corner', 'blob' or a relalt.Refine");
}

struct Field {
  const char* name;
  enum Kind { real, integer, boolean, refine } kind;
  double TrackerOptions::*d = nullptr;
  int TrackerOptions::*i = nullptr;
  bool TrackerOptions::*b = nullptr;
  const char* doc;
};

constexpr std::size_t kFields = 31;

/// Every TrackerOptions field, in declaration order: the Python keywords and attributes.
const std::array<Field, kFields>& fields() {
  using O = TrackerOptions;
  static const std::array<Field, kFields> f = {{
      {"refine", Field::refine, nullptr, nullptr, nullptr, "what init() does to a seed: 'none' (the seed is the point), 'corner', 'blob'"},
      {"seed_radius", Field::real, &O::seed_radius, nullptr, nullptr, "px, refine='corner': the corner must lie within this radius of the seed"},
      {"corner_quality", Field::real, &O::corner_quality, nullptr, nullptr, "goodFeaturesToTrack qualityLevel"},
      {"corner_block_size", Field::integer, nullptr, &O::corner_block_size, nullptr, "goodFeaturesToTrack blockSize"},
      {"subpix_half_window", Field::integer, nullptr, &O::subpix_half_window, nullptr, "cornerSubPix half window"},
      {"corner_ambiguity", Field::real, &O::corner_ambiguity, nullptr, nullptr, "refine='corner': a second corner this strong (relative) nearby is ambiguous"},
      {"blob_max_radius", Field::real, &O::blob_max_radius, nullptr, nullptr, "px, refine='blob': largest blob radius"},
      {"blob_min_contrast", Field::real, &O::blob_min_contrast, nullptr, nullptr, "grey levels, refine='blob': blob vs its surround"},
      {"min_isotropy", Field::real, &O::min_isotropy, nullptr, nullptr, "smallest/largest structure-tensor eigenvalue below this: a straight edge"},
      {"suggest_radius", Field::real, &O::suggest_radius, nullptr, nullptr, "px: where a refused seed's suggestion is looked for"},
      {"min_separation", Field::real, &O::min_separation, nullptr, nullptr, "px: points closer than this coincide"},
      {"window", Field::integer, nullptr, &O::window, nullptr, "LK window side (odd)"},
      {"max_level", Field::integer, nullptr, &O::max_level, nullptr, "pyramid levels above full resolution"},
      {"max_motion", Field::real, &O::max_motion, nullptr, nullptr, "px: largest distance of the true position from the prediction"},
      {"lk_iterations", Field::integer, nullptr, &O::lk_iterations, nullptr, "LK iterations per level"},
      {"lk_epsilon", Field::real, &O::lk_epsilon, nullptr, nullptr, "px: LK convergence step"},
      {"min_eigen", Field::real, &O::min_eigen, nullptr, nullptr, "minimum eigenvalue threshold (OpenCV's minEigThreshold units)"},
      {"fb_threshold", Field::real, &O::fb_threshold, nullptr, nullptr, "px: forward–backward error above this → lost"},
      {"predict", Field::boolean, nullptr, nullptr, &O::predict, "constant-velocity prediction"},
      {"affine_refine", Field::boolean, nullptr, nullptr, &O::affine_refine, "affine alignment to a key window"},
      {"affine_iterations", Field::integer, nullptr, &O::affine_iterations, nullptr, "iteration cap of the alignment"},
      {"rekey_deformation", Field::real, &O::rekey_deformation, nullptr, nullptr, "new key window beyond this deformation"},
      {"template_size", Field::integer, nullptr, &O::template_size, nullptr, "side (odd) of the NCC template"},
      {"min_quality", Field::real, &O::min_quality, nullptr, nullptr, "NCC with the template below this → lost"},
      {"template_update_quality", Field::real, &O::template_update_quality, nullptr, nullptr, "refresh the template only above this NCC"},
      {"template_update_fb", Field::real, &O::template_update_fb, nullptr, nullptr, "... and at most this forward–backward error (px)"},
      {"search_radius", Field::real, &O::search_radius, nullptr, nullptr, "px: re-acquisition search around the prediction"},
      {"reacquire_threshold", Field::real, &O::reacquire_threshold, nullptr, nullptr, "NCC peak needed to re-acquire"},
      {"coast_damping", Field::real, &O::coast_damping, nullptr, nullptr, "per-frame factor on a lost point's own velocity"},
      {"pixel_sigma_scale", Field::real, &O::pixel_sigma_scale, nullptr, nullptr, "factor on the σ of position_cov (fitted)"},
      {"pixel_sigma_floor", Field::real, &O::pixel_sigma_floor, nullptr, nullptr, "px: added in quadrature to position_cov's σ (fitted)"},
  }};
  return f;
}

TrackerOptions options_from(const py::kwargs& kw, const char* who) {
  TrackerOptions o;
  for (auto item : kw) {
    const std::string key = py::str(item.first);
    bool known = false;
    for (const Field& f : fields()) {
      if (key != f.name) continue;
      known = true;
      switch (f.kind) {
        case Field::real: o.*(f.d) = take_double(item.second, f.name); break;
        case Field::integer: o.*(f.i) = take_int(item.second, f.name); break;
        case Field::boolean: o.*(f.b) = take_bool(item.second, f.name); break;
        case Field::refine: o.refine = take_refine(item.second, f.name); break;
      }
    }
    if (!known) throw py::type_error(std::string(who) + "() got an unexpected keyword argument '" + key + "'");
  }
  const char* why = Tracker::describe_options(o);
  if (why[0] != '\0') throw py::value_error(std::string("bad tracker option: ") + why);
  return o;
}

py::object field_value(const TrackerOptions& o, const Field& f) {
  switch (f.kind) {
    case Field::real: return py::float_(o.*(f.d));
    case Field::integer: return py::int_(o.*(f.i));
    case Field::boolean: return py::bool_(o.*(f.b));
    case Field::refine: return py::str(to_string(o.refine));
  }
  return py::none();
}

/// The signature of TrackerOptions(**kw) and Tracker(**kw), every keyword with its type and
/// default (the first line of their docstrings: they parse their keywords themselves).
std::string options_signature() {
  const TrackerOptions defaults;
  std::string s = "__init__(self, *";
  for (const Field& f : fields()) {
    const char* type = f.kind == Field::real      ? "typing.SupportsFloat"
                       : f.kind == Field::integer ? "typing.SupportsIndex"
                       : f.kind == Field::boolean ? "bool"
                                                  : "str | relalt._core.Refine";
    s += std::string(", ") + f.name + ": " + type + " = " + std::string(py::repr(field_value(defaults, f)));
  }
  return s + ") -> None";
}

// --- results -----------------------------------------------------------------------------------

template <typename F>
py::array_t<double> per_point(const TrackResult& r, F f) {
  py::array_t<double> a(2);
  auto m = a.mutable_unchecked<1>();
  for (int i = 0; i < 2; ++i) m(i) = f(r.points[static_cast<std::size_t>(i)]);
  return a;
}

std::string point_str(int i, const cv::Point2d& p) {
  std::ostringstream os;
  os << "point " << i << " (u=" << p.x << ", v=" << p.y << ")";
  return os.str();
}

template <typename F>
py::array_t<double> per_point_xy(const TrackResult& r, F f) {
  py::array_t<double> a({py::ssize_t(2), py::ssize_t(2)});
  auto v = a.mutable_unchecked<2>();
  for (int i = 0; i < 2; ++i) {
    const cv::Point2d q = f(r.points[static_cast<std::size_t>(i)]);
    v(i, 0) = q.x;
    v(i, 1) = q.y;
  }
  return a;
}

/// Why init() refused point i, in words a user can act on.
std::string refusal(const TrackResult& r, int i, const cv::Point2d& seed, const TrackerOptions& o) {
  const TrackedPoint& p = r.points[static_cast<std::size_t>(i)];
  std::string m = point_str(i, seed);
  switch (p.cause) {
    case LossCause::low_texture:
      m += " cannot be tracked: its patch is flat (smallest structure-tensor eigenvalue " + num(p.min_eigen) +
           " < min_eigen=" + num(o.min_eigen) + ")";
      break;
    case LossCause::edge:
      m += " cannot be tracked: its patch is a straight edge, along which the point could slide (aperture "
           "problem: eigenvalue ratio " + num(p.isotropy) + " < min_isotropy=" + num(o.min_isotropy) + ")";
      break;
    case LossCause::no_corner:
      return m + ": refine='corner' found no corner within seed_radius=" + num(o.seed_radius) + " px";
    case LossCause::ambiguous_corner: {
      const auto& c = p.corner_candidates;
      return m + ": refine='corner' found two corners of similar strength near it, at (u=" + num(c[0].x) +
             ", v=" + num(c[0].y) + ") and (u=" + num(c[1].x) + ", v=" + num(c[1].y) +
             "), and will not choose: give the one you mean as the point, with refine='none' (which tracks "
             "the point as given)";
    }
    case LossCause::no_blob:
      return m + ": refine='blob' found no closed bright or dark blob under it (contrast >= " +
             num(o.blob_min_contrast) + ", radius <= " + num(o.blob_max_radius) + " px)";
    default: return m + ": " + to_string(p.cause);
  }
  if (std::isfinite(p.suggestion.x))
    m += "; the most trackable spot within " + num(o.suggest_radius) + " px is (u=" + num(p.suggestion.x) +
         ", v=" + num(p.suggestion.y) + "), " + num(cv::norm(p.suggestion - seed)) +
         " px away, if that is the physical point you mean";
  else
    m += "; nothing trackable within " + num(o.suggest_radius) + " px";
  return m;
}

}  // namespace

std::string init_failure(const TrackResult& r, const cv::Point2d& seed0, const cv::Point2d& seed1,
                         const TrackerOptions& o) {
  switch (r.status) {
    case TrackStatus::untrackable_seed:
    case TrackStatus::no_corner_near_seed:
    case TrackStatus::no_blob_at_seed: {
      std::string why;
      for (int i = 0; i < 2; ++i) {
        const LossCause c = r.points[static_cast<std::size_t>(i)].cause;
        if (c != LossCause::not_initialized && c != LossCause::none)
          why += (why.empty() ? "" : "; and ") + refusal(r, i, i ? seed1 : seed0, o);
      }
      return why + " (TrackerError.result has the details)";
    }
    case TrackStatus::seeds_coincide:
      return "the two points are closer than min_separation=" + num(o.min_separation) + " px";
    default: return describe(r.status);
  }
}

void raise_track(const TrackResult& r, const std::string& msg) {
  py::object cls = py::module_::import("relalt._errors").attr("TrackerError");
  py::object exc = cls(py::cast(r.status), msg, py::cast(r));
  PyErr_SetObject(cls.ptr(), exc.ptr());
  throw py::error_already_set();
}

void bind_tracker(py::module_& m) {
  py::native_enum<TrackStatus>(m, "TrackStatus", "enum.IntEnum",
                               "Outcome of Tracker.init/update as a whole (relalt::TrackStatus).")
      .value("ok", TrackStatus::ok)
      .value("not_initialized", TrackStatus::not_initialized)
      .value("bad_options", TrackStatus::bad_options)
      .value("empty_frame", TrackStatus::empty_frame)
      .value("bad_frame_type", TrackStatus::bad_frame_type)
      .value("frame_size_changed", TrackStatus::frame_size_changed)
      .value("bad_seed", TrackStatus::bad_seed)
      .value("no_corner_near_seed", TrackStatus::no_corner_near_seed)
      .value("seeds_coincide", TrackStatus::seeds_coincide)
      .value("internal_error", TrackStatus::internal_error)
      .value("untrackable_seed", TrackStatus::untrackable_seed)
      .value("no_blob_at_seed", TrackStatus::no_blob_at_seed)
      .finalize();
  py::native_enum<PointState>(m, "PointState", "enum.IntEnum", "Per-point tracker state.")
      .value("tracking", PointState::tracking)
      .value("lost", PointState::lost)
      .value("reacquired", PointState::reacquired)
      .finalize();
  py::native_enum<LossCause>(m, "LossCause", "enum.IntEnum", "Why a point is lost (none when it is not).")
      .value("none", LossCause::none)
      .value("not_initialized", LossCause::not_initialized)
      .value("no_corner", LossCause::no_corner)
      .value("low_texture", LossCause::low_texture)
      .value("lk_failed", LossCause::lk_failed)
      .value("left_frame", LossCause::left_frame)
      .value("too_far", LossCause::too_far)
      .value("fb_error", LossCause::fb_error)
      .value("low_quality", LossCause::low_quality)
      .value("not_found", LossCause::not_found)
      .value("edge", LossCause::edge)
      .value("ambiguous_corner", LossCause::ambiguous_corner)
      .value("no_blob", LossCause::no_blob)
      .value("slid", LossCause::slid)
      .finalize();
  py::native_enum<Refine>(m, "Refine", "enum.IntEnum",
                          "What Tracker.init does to a seed: none (the seed is the point), corner, blob.")
      .value("none", Refine::none)
      .value("corner", Refine::corner)
      .value("blob", Refine::blob)
      .finalize();

  py::class_<TrackResult>(m, "TrackResult",
                          "One frame's result: per point state, position (u, v) in full-frame pixels "
                          "(origin at the centre of the top-left pixel), forward–backward error and quality.")
      .def_property_readonly("status", [](const TrackResult& r) { return r.status; })
      .def_property_readonly("points", [](const TrackResult& r) {
        py::array_t<double> a({py::ssize_t(2), py::ssize_t(2)});
        auto v = a.mutable_unchecked<2>();
        for (int i = 0; i < 2; ++i) {
          v(i, 0) = r.points[static_cast<std::size_t>(i)].position.x;
          v(i, 1) = r.points[static_cast<std::size_t>(i)].position.y;
        }
        return a;
      }, "(2, 2) float64 [[u1, v1], [u2, v2]]: measured when tracking or reacquired, the prediction when lost")
      .def_property_readonly("states", [](const TrackResult& r) {
        return py::make_tuple(r.points[0].state, r.points[1].state);
      }, "(PointState, PointState)")
      .def_property_readonly("causes", [](const TrackResult& r) {
        return py::make_tuple(r.points[0].cause, r.points[1].cause);
      }, "(LossCause, LossCause): why each point is lost (LossCause.none when it is not)")
      .def_property_readonly("fb_error", [](const TrackResult& r) {
        return per_point(r, [](const TrackedPoint& p) { return p.fb_error; });
      }, "(2,) float64 px: forward–backward error, NaN when not measured")
      .def_property_readonly("quality", [](const TrackResult& r) {
        return per_point(r, [](const TrackedPoint& p) { return p.quality; });
      }, "(2,) float64: NCC with the point's template in [-1, 1], NaN when not measured")
      .def_property_readonly("min_eigen", [](const TrackResult& r) {
        return per_point(r, [](const TrackedPoint& p) { return p.min_eigen; });
      }, "(2,) float64: LK's minimum eigenvalue (OpenCV's minEigThreshold units), NaN when not measured")
      .def_property_readonly("refine_offsets", [](const TrackResult& r) {
        return per_point_xy(r, [](const TrackedPoint& p) { return p.refine_offset; });
      }, "(2, 2) float64 px: what init()'s refinement moved each seed by (zeros with refine='none')")
      .def_property_readonly("trackability", [](const TrackResult& r) {
        return per_point(r, [](const TrackedPoint& p) { return p.trackability; });
      }, "(2,) float64: smallest structure-tensor eigenvalue of each point's patch at init (min_eigen's units)")
      .def_property_readonly("isotropy", [](const TrackResult& r) {
        return per_point(r, [](const TrackedPoint& p) { return p.isotropy; });
      }, "(2,) float64: smallest/largest structure-tensor eigenvalue at init (≈ 0 on a straight edge)")
      .def_property_readonly("suggestions", [](const TrackResult& r) {
        return per_point_xy(r, [](const TrackedPoint& p) { return p.suggestion; });
      }, "(2, 2) float64: for a seed init() refused as untrackable, the most trackable spot nearby; NaN otherwise")
      .def_property_readonly("position_cov", [](const TrackResult& r) {
        py::array_t<double> a({py::ssize_t(2), py::ssize_t(2), py::ssize_t(2)});
        auto v = a.mutable_unchecked<3>();
        for (int i = 0; i < 2; ++i)
          for (int j = 0; j < 2; ++j)
            for (int k = 0; k < 2; ++k) v(i, j, k) = r.points[static_cast<std::size_t>(i)].position_cov(j, k);
        return a;
      }, "(2, 2, 2) float64 px²: each point's position covariance from the tracker's evidence in this "
         "frame (alignment residual and Hessian, forward-backward error, the key's own error); NaN when "
         "not measured and at init")
      .def_property_readonly("corner_candidates", [](const TrackResult& r) {
        py::array_t<double> a({py::ssize_t(2), py::ssize_t(2), py::ssize_t(2)});
        auto v = a.mutable_unchecked<3>();
        for (int i = 0; i < 2; ++i)
          for (int k = 0; k < 2; ++k) {
            const cv::Point2d& q = r.points[static_cast<std::size_t>(i)].corner_candidates[static_cast<std::size_t>(k)];
            v(i, k, 0) = q.x;
            v(i, k, 1) = q.y;
          }
        return a;
      }, "(2, 2, 2) float64 px: for a seed init() refused as ambiguous_corner, the two corners it could mean "
         "(point, candidate, u/v; the strongest first); NaN otherwise")
      .def_property_readonly("frames_lost", [](const TrackResult& r) {
        return py::make_tuple(r.points[0].frames_lost, r.points[1].frames_lost);
      }, "(int, int): consecutive frames lost")
      .def_property_readonly("both_measured", &TrackResult::both_measured,
                             "status ok and neither point lost")
      .def("__repr__", [](const TrackResult& r) {
        std::ostringstream os;
        os << "TrackResult(status=" << to_string(r.status);
        for (int i = 0; i < 2; ++i) {
          const TrackedPoint& p = r.points[static_cast<std::size_t>(i)];
          os << ", p" << i << "=(" << p.position.x << ", " << p.position.y << ", " << to_string(p.state);
          if (p.state == PointState::lost) os << ": " << to_string(p.cause);
          os << ")";
        }
        return os.str() + ")";
      });

  py::class_<TrackerOptions> opts(m, "TrackerOptions",
                                  "Tracker options (relalt::TrackerOptions), read-only; TrackerOptions() holds "
                                  "the defaults. TrackerOptions(**kw) validates like Tracker(**kw).");
  const std::string init_doc = options_signature();
  {
    py::options no_generated_signature;  // the docstring's first line is the real signature
    no_generated_signature.disable_function_signatures();
    opts.def(py::init([](const py::kwargs& kw) { return options_from(kw, "TrackerOptions"); }), init_doc.c_str());
  }
  // One getter per kind, so that each property's signature has its type.
  for (const Field& f : fields()) {
    switch (f.kind) {
      case Field::real: opts.def_property_readonly(f.name, [f](const TrackerOptions& o) { return o.*(f.d); }, f.doc); break;
      case Field::integer: opts.def_property_readonly(f.name, [f](const TrackerOptions& o) { return o.*(f.i); }, f.doc); break;
      case Field::boolean: opts.def_property_readonly(f.name, [f](const TrackerOptions& o) { return o.*(f.b); }, f.doc); break;
      case Field::refine:
        opts.def_property_readonly(f.name, [](const TrackerOptions& o) { return std::string(to_string(o.refine)); }, f.doc);
        break;
    }
  }
  opts.def("__repr__", [](const TrackerOptions& o) {
    std::string s = "TrackerOptions(";
    for (std::size_t k = 0; k < kFields; ++k)
      s += std::string(k ? ", " : "") + fields()[k].name + "=" + std::string(py::repr(field_value(o, fields()[k])));
    return s + ")";
  });
  opts.def("__eq__", [](const TrackerOptions& a, const TrackerOptions& b) {
    for (const Field& f : fields())
      if (!field_value(a, f).equal(field_value(b, f))) return false;
    return true;
  });
  opts.def("_asdict", [](const TrackerOptions& o) {
    py::dict d;
    for (const Field& f : fields()) d[f.name] = field_value(o, f);
    return typed::OptionsDict(std::move(d));
  }, "the options as keyword arguments: Tracker(**options._asdict())");

  py::class_<Tracker> tracker(m, "Tracker",
                      "Two-point tracker: the given points (or, on request, refined to a corner or blob centre), pyramidal Lucas–Kanade on regions around the "
                      "points (cost independent of the frame size), forward–backward check, appearance "
                      "check, NCC re-acquisition.\n\n"
                      "Tracker(**options): keyword options as in TrackerOptions (TrackerOptions() shows the "
                      "defaults); an unknown keyword raises TypeError, a bad value ValueError.\n"
                      "Images: numpy uint8 (H, W) grey or (H, W, 3) BGR, used without copying. init() and "
                      "update() release the GIL; a Tracker must not be used from two threads at once.");
  {
    py::options no_generated_signature;
    no_generated_signature.disable_function_signatures();
    tracker.def(py::init([](const py::kwargs& kw) { return std::make_unique<Tracker>(options_from(kw, "Tracker")); }),
                init_doc.c_str());
  }
  tracker
      .def("init", [](Tracker& t, typed::Image image, typed::ArrayLike points) {
        py::array keep;
        const cv::Mat frame = image_view(image, "image", &keep);
        const DArray p = as_array(points, "points");
        check_shape(p, "points", {2, 2});
        check_finite(p, "points");
        const cv::Point2d a(p.at(0, 0), p.at(0, 1)), b(p.at(1, 0), p.at(1, 1));
        for (int i = 0; i < 2; ++i) {
          const cv::Point2d q = i ? b : a;
          if (!(q.x >= 0 && q.y >= 0 && q.x <= frame.cols - 1 && q.y <= frame.rows - 1))
            throw py::value_error("points: " + point_str(i, q) + " is outside the image (" +
                                  std::to_string(frame.cols) + " × " + std::to_string(frame.rows) + ")");
        }
        TrackResult r;
        {
          py::gil_scoped_release nogil;
          r = t.init(frame, a, b);
        }
        if (r.status != TrackStatus::ok) raise_track(r, "init: " + init_failure(r, a, b, t.options()));

        return r;
      }, py::arg("image"), py::arg("points"),
      "Start tracking the points (2, 2) [[u1, v1], [u2, v2]]: as given (refine='none', the default) or "
      "refined ('corner', 'blob'; the offset is in .refine_offsets). Raises TypeError/ValueError for bad "
      "arguments and relalt.TrackerError (a ValueError with .status and .result) when a point's patch cannot "
      "be tracked (flat, or a straight edge: the message suggests a trackable spot nearby) or the requested "
      "refinement finds nothing unambiguous. A point is never moved without being asked.")
      .def("update", [](Tracker& t, typed::Image image) {
        py::array keep;
        const cv::Mat frame = image_view(image, "image", &keep);
        TrackResult r;
        {
          py::gil_scoped_release nogil;
          r = t.update(frame);
        }
        switch (r.status) {
          case TrackStatus::ok: return r;
          case TrackStatus::not_initialized: throw std::runtime_error("update: call init() first");
          case TrackStatus::frame_size_changed:
            throw py::value_error("image: its size changed since init() (call init() again), got shape " +
                                  shape_str(keep));
          default: raise_track(r, std::string("update: ") + describe(r.status));
        }
      }, py::arg("image"),
      "Track both points into the next image (same size as init's). A lost point is a state in the "
      "result, not an error.")
      .def("reset", &Tracker::reset, "Forget the track.")
      .def_property_readonly("initialized", &Tracker::initialized)
      .def_property_readonly("roi_size", &Tracker::roi_size, "side of each point's square region of interest [px]")
      .def_property_readonly("options", [](const Tracker& t) { return t.options(); }, "the options in effect (a copy)");
}

}  // namespace relalt::bind

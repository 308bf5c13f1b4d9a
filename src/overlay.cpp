// Overlay: one frame's annotation, zoomed crops, the contact sheet, the video writer.
#include "relalt/overlay.hpp"

#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <system_error>

namespace relalt {

const char* to_string(OverlayStatus s) noexcept {
  switch (s) {
    case OverlayStatus::ok: return "ok";
    case OverlayStatus::empty_frame: return "empty_frame";
    case OverlayStatus::bad_frame_type: return "bad_frame_type";
    case OverlayStatus::bad_argument: return "bad_argument";
    case OverlayStatus::frame_size_changed: return "frame_size_changed";
    case OverlayStatus::not_open: return "not_open";
    case OverlayStatus::cannot_write: return "cannot_write";
    case OverlayStatus::internal_error: return "internal_error";
  }
  return "unknown";
}

const cv::Scalar& state_colour(PointState state) noexcept {
  switch (state) {
    case PointState::tracking: return overlay_colour::tracking;
    case PointState::reacquired: return overlay_colour::reacquired;
    case PointState::lost: break;
  }
  return overlay_colour::lost;
}

std::string status_text(const PipelineResult& r) {
  switch (r.status) {
    case PipelineStatus::ok: return "ok";
    case PipelineStatus::not_started: return "not_started: tracking has not started";
    case PipelineStatus::track_failed: return std::string("track_failed: ") + to_string(r.track_status);
    case PipelineStatus::point_lost: {
      std::string s = "point_lost:";
      const char* sep = " ";
      // A known shape's N points, else the two (PipelineResult::points).
      const bool shape = r.n_points > 2;
      for (int i = 0; i < (shape ? r.n_points : 2); ++i) {
        const TrackedPoint& p = shape ? r.shape_points[static_cast<std::size_t>(i)] : r.points[static_cast<std::size_t>(i)];
        if (p.state != PointState::lost) continue;
        s += sep + std::string("point ") + char('1' + i) + " lost (" + to_string(p.cause) + ")";
        sep = ", ";
      }
      return s;
    }
    case PipelineStatus::no_telemetry: return std::string("no_telemetry: ") + to_string(r.telemetry_status);
    case PipelineStatus::estimate_failed: return std::string("estimate_failed: ") + to_string(r.estimate_status);
    case PipelineStatus::rejected: return "rejected: the filter's gate rejected the estimate";
    case PipelineStatus::bad_input: return "bad_input: a bad time stamp or frame";
    case PipelineStatus::inconsistent: {
      char buf[96];
      std::snprintf(buf, sizeof buf, "inconsistent: the %s disagree (chi2 %.1f, %d dof)",
                    r.n_pad_markers > 0 ? "corners and the pad's layout" : "known distances", r.chi2, r.dof);
      return buf;
    }
    case PipelineStatus::not_detected: return std::string("not_detected: ") + to_string(r.detect_status);
  }
  return to_string(r.status);
}

FrameAnnotation annotation(const PipelineResult& r) {
  FrameAnnotation a;
  a.frame = r.frame;
  a.time = r.time;
  a.outline = r.n_pad_markers > 0 ? 4 : 0;
  int n = 0;
  for (int m = 0; m < std::min(r.n_pad_markers, kMaxPadMarkers); ++m) {  // a pad: every found marker's corners
    if (!r.pad_corners.found[std::size_t(m)]) continue;
    for (const Vec2& c : r.pad_corners.corners[std::size_t(m)]) {
      a.points[std::size_t(n)] = {c.x(), c.y()};
      a.states[std::size_t(n++)] = PointState::tracking;
    }
  }
  if (n >= 2) {
    a.n_points = n;
  } else {
    // A known shape's N points, else the two.
    a.n_points = r.n_points > 2 && r.n_pad_markers == 0 ? std::min(r.n_points, kMaxShapePoints) : 2;
    for (std::size_t i = 0; i < std::size_t(a.n_points); ++i) {
      const TrackedPoint& p = a.n_points > 2 ? r.shape_points[i] : r.points[i];
      a.points[i] = p.position;
      a.states[i] = p.state;
    }
  }
  a.altitude = r.altitude;
  a.altitude_sigma = r.altitude_sigma;
  a.has_estimate = r.has_estimate();
  a.status = status_text(r);
  return a;
}

namespace {

constexpr int kShift = 4;  // sub-pixel drawing: coordinates in 1/16 px
constexpr double kOne = 1 << kShift;
const cv::Scalar kText{235, 235, 235};
const cv::Scalar kBackground{40, 40, 40};
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

// Finite and small enough for OpenCV's fixed-point coordinates; anything else is not drawn.
bool drawable(const cv::Point2d& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::abs(p.x) < 1e6 && std::abs(p.y) < 1e6; }

cv::Point fixed(const cv::Point2d& p) { return {cvRound(p.x * kOne), cvRound(p.y * kOne)}; }

OverlayStatus check_image(const cv::Mat& m) {
  if (m.empty()) return OverlayStatus::empty_frame;
  if (m.type() != CV_8UC1 && m.type() != CV_8UC3) return OverlayStatus::bad_frame_type;
  return OverlayStatus::ok;
}

void to_bgr(const cv::Mat& in, cv::Mat& out) {
  if (in.channels() == 1) cv::cvtColor(in, out, cv::COLOR_GRAY2BGR);
  else in.copyTo(out);
}

void set_pixel(cv::Mat& img, const cv::Point2d& p, const cv::Scalar& c) {
  const int u = cvRound(p.x), v = cvRound(p.y);
  if (u >= 0 && v >= 0 && u < img.cols && v < img.rows)
    img.at<cv::Vec3b>(v, u) = cv::Vec3b(cv::saturate_cast<uchar>(c[0]), cv::saturate_cast<uchar>(c[1]),
                                        cv::saturate_cast<uchar>(c[2]));
}

std::string fmt(const char* f, double a, double b = 0.0, double c = 0.0) {
  char buf[128];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

/// Sizes of marks and text for one picture.
struct Style {
  double radius = 8;   // circle radius, px of the picture
  int thickness = 1;
  double font = 0.45;
  int font_thickness = 1;
  int line_h = 18;

  static Style for_size(cv::Size s) {
    Style st;
    const double m = std::min(s.width, s.height);
    st.radius = std::max(6.0, std::round(m / 60.0));
    st.thickness = m >= 900 ? 3 : 2;  // thinner rings do not survive a video codec's chroma subsampling
    st.font = std::clamp(m / 800.0, 0.4, 1.2);
    st.font_thickness = st.font >= 0.8 ? 2 : 1;
    st.line_h = text_height(st) + static_cast<int>(std::lround(8 * st.font));
    return st;
  }
  static int text_height(const Style& st) {
    int base = 0;
    const cv::Size t = cv::getTextSize("Ag", kFont, st.font, st.font_thickness, &base);
    return t.height + base;
  }
};

int text_width(const std::string& s, const Style& st) {
  int base = 0;
  return cv::getTextSize(s, kFont, st.font, st.font_thickness, &base).width;
}

/// Text, with a dark outline (legible on any background) unless it is on a dark box already: the
/// outline's thick anti-aliased strokes are most of a frame's drawing time. `org` is the
/// baseline's left end.
void put(cv::Mat& img, const std::string& s, cv::Point org, const cv::Scalar& c, const Style& st,
         bool outline = true) {
  if (outline) cv::putText(img, s, org, kFont, st.font, cv::Scalar(0, 0, 0), st.font_thickness + 2, cv::LINE_8);
  cv::putText(img, s, org, kFont, st.font, c, st.font_thickness, cv::LINE_AA);
}

/// A line of differently coloured pieces; returns its width.
struct Piece {
  std::string text;
  cv::Scalar colour;
};
using Line = std::vector<Piece>;

int line_width(const Line& l, const Style& st) {
  int w = 0;
  for (const Piece& p : l) w += text_width(p.text, st);
  return w;
}

void put_line(cv::Mat& img, const Line& l, cv::Point org, const Style& st, bool outline = false) {
  for (const Piece& p : l) {
    put(img, p.text, org, p.colour, st, outline);
    org.x += text_width(p.text, st);
  }
}

/// Word-wraps plain text to lines no wider than max_w (a single long word stays whole).
std::vector<Line> wrap(const std::string& s, const cv::Scalar& c, int max_w, const Style& st) {
  std::vector<Line> out;
  std::string cur;
  std::size_t i = 0;
  while (i < s.size()) {
    std::size_t j = s.find(' ', i);
    if (j == std::string::npos) j = s.size();
    const std::string word = s.substr(i, j - i);
    const std::string next = cur.empty() ? word : cur + " " + word;
    if (!cur.empty() && text_width(next, st) > max_w) {
      out.push_back({{cur, c}});
      cur = word;
    } else {
      cur = next;
    }
    i = j + 1;
  }
  if (!cur.empty() || out.empty()) out.push_back({{cur, c}});
  return out;
}

std::string altitude_text(const FrameAnnotation& a) {
  if (!std::isfinite(a.altitude)) return "no estimate";
  if (!std::isfinite(a.altitude_sigma)) return fmt("h %.3f m", a.altitude);
  return fmt("h %.3f +/- %.3f m", a.altitude, a.altitude_sigma);
}

/// The points drawn: 2, a known shape's N, or a pad's corners.
std::size_t count(const FrameAnnotation& a) {
  return std::size_t(std::clamp(a.n_points, 2, kMaxAnnotationPoints));
}

/// The points numbered, listed and cropped (a contact sheet's panel): the first kMaxShapePoints.
std::size_t numbered(const FrameAnnotation& a) { return std::min(count(a), std::size_t(kMaxShapePoints)); }

Line states_line(const FrameAnnotation& a) {
  Line l;
  for (std::size_t i = 0; i < numbered(a); ++i) {
    l.push_back({(i ? "  P" : "P") + std::to_string(i + 1) + " ", kText});
    l.push_back({to_string(a.states[i]), state_colour(a.states[i])});
  }
  if (count(a) > numbered(a)) l.push_back({"  (" + std::to_string(count(a)) + " corners)", kText});
  return l;
}

bool has_click(const FrameAnnotation& a, std::size_t i) { return drawable(a.clicks[i]) && drawable(a.points[i]); }

/// "+7.1,-6.8 (9.8 px)": tracked − click.
std::string offset_text(const FrameAnnotation& a, std::size_t i) {
  const cv::Point2d d = a.points[i] - a.clicks[i];
  // Rounded to the tenth first, and −0 made +0: an offset of −1e-7 (a CSV's 9 digits) and one of
  // exactly 0 must read the same.
  auto tenth = [](double v) { return std::round(v * 10.0) / 10.0 + 0.0; };
  return fmt("%+.1f,%+.1f (%.1f px)", tenth(d.x), tenth(d.y), tenth(std::hypot(d.x, d.y)));
}

/// The marks (segment, clicks, circles, centre pixels), positions mapped by `map`.
template <class Map>
void draw_marks(cv::Mat& img, const FrameAnnotation& a, const Map& map, double radius, int thickness,
                bool segment = true) {
  const std::size_t np = count(a);
  std::array<cv::Point2d, kMaxAnnotationPoints> p;
  std::array<cv::Point2d, 2> c;
  std::array<bool, kMaxAnnotationPoints> has_p{};
  std::array<bool, 2> has_c{};
  for (std::size_t i = 0; i < np; ++i) {
    has_p[i] = drawable(a.points[i]);
    if (has_p[i]) p[i] = map(a.points[i]);
    has_p[i] = has_p[i] && drawable(p[i]);
  }
  for (std::size_t i = 0; i < 2; ++i) {
    has_c[i] = drawable(a.clicks[i]);
    if (has_c[i]) c[i] = map(a.clicks[i]);
    has_c[i] = has_c[i] && drawable(c[i]);
  }
  // Two points: their segment; N: the closed outline through them in order (or through each
  // group of a.outline: a pad's markers are not joined to each other).
  const std::size_t group = a.outline > 2 && std::size_t(a.outline) < np ? std::size_t(a.outline) : np;
  for (std::size_t i = 0; segment && i < (np == 2 ? 1 : np); ++i) {
    const std::size_t g0 = i - i % group, gn = std::min(group, np - g0);
    const std::size_t j = g0 + (i - g0 + 1) % gn;
    if (gn < 2 || j == i) continue;
    if (!has_p[i] || !has_p[j]) continue;
    const cv::Point2d d = p[j] - p[i];
    const double n = std::hypot(d.x, d.y);
    if (n > 2 * radius + 2) {  // from circle to circle, leaving the points themselves visible
      const cv::Point2d e = d * ((radius + 1) / n);
      cv::line(img, fixed(p[i] + e), fixed(p[j] - e),
               a.has_estimate ? overlay_colour::segment : overlay_colour::segment_no_estimate, thickness,
               cv::LINE_AA, kShift);
    }
  }
  for (std::size_t i = 0; i < 2; ++i) {
    if (!has_c[i]) continue;
    const cv::Point2d h(radius, 0), v(0, radius);
    cv::line(img, fixed(c[i] - h), fixed(c[i] + h), overlay_colour::click, thickness, cv::LINE_AA, kShift);
    cv::line(img, fixed(c[i] - v), fixed(c[i] + v), overlay_colour::click, thickness, cv::LINE_AA, kShift);
  }
  for (std::size_t i = 0; i < np; ++i)
    if (has_p[i])
      cv::circle(img, fixed(p[i]), cvRound(radius * kOne), state_colour(a.states[i]), thickness, cv::LINE_AA, kShift);
  for (std::size_t i = 0; i < 2; ++i)
    if (has_c[i]) set_pixel(img, c[i], overlay_colour::click);
  for (std::size_t i = 0; i < np; ++i)
    if (has_p[i]) set_pixel(img, p[i], state_colour(a.states[i]));
}

/// Everything draw_frame() draws, on a BGR picture of the frame scaled by `scale`.
void draw_on(cv::Mat& img, const FrameAnnotation& a, double scale) {
  const Style st = Style::for_size(img.size());
  // Pixel centres stay pixel centres under scaling: u' = (u + 0.5)·scale − 0.5.
  const auto map = [scale](const cv::Point2d& q) { return (q + cv::Point2d(0.5, 0.5)) * scale - cv::Point2d(0.5, 0.5); };
  // Text first, marks last: a label or the box never hides a point.
  // The text box, in the top-left corner unless a point is under it.
  std::vector<Line> lines;
  std::string head;
  if (a.frame >= 0) head = "frame " + std::to_string(a.frame);
  if (std::isfinite(a.time)) head += (head.empty() ? "" : "   ") + fmt("t %.3f s", a.time);
  if (!head.empty()) lines.push_back({{head, kText}});
  lines.push_back({{altitude_text(a), kText}});
  const int max_w = std::max(40, img.cols - 16);
  if (!a.status.empty()) {
    const bool ok = a.status == "ok";
    for (Line& l : wrap(a.status, ok ? kText : overlay_colour::lost, max_w, st)) lines.push_back(std::move(l));
  }
  lines.push_back(states_line(a));
  int bw = 0;
  for (const Line& l : lines) bw = std::max(bw, line_width(l, st));
  bw = std::min(bw + 10, img.cols);
  const int bh = std::min(static_cast<int>(lines.size()) * st.line_h + 8, img.rows);
  cv::Rect box(0, 0, bw, bh);
  for (std::size_t i = 0; i < count(a); ++i) {
    if (!drawable(a.points[i])) continue;
    const cv::Point2d q = map(a.points[i]);
    const double m = st.radius + 4;
    if (q.x > box.x - m && q.x < box.x + box.width + m && q.y > box.y - m && q.y < box.y + box.height + m)
      box.y = img.rows - bh;
  }
  cv::Mat roi = img(box);
  roi.convertTo(roi, -1, 0.35);  // darkened, not opaque: the image stays faintly visible
  for (std::size_t k = 0; k < lines.size(); ++k)
    put_line(img, lines[k], {box.x + 5, box.y + 4 + static_cast<int>(k + 1) * st.line_h - 6}, st);
  for (std::size_t i = 0; i < (count(a) > numbered(a) ? 0 : count(a)); ++i) {  // a pad's corners: no numbers
    if (!drawable(a.points[i])) continue;
    const cv::Point2d q = map(a.points[i]);
    if (!drawable(q)) continue;
    std::string label(1, char('1' + i));
    if (i < 2 && has_click(a, i)) label += " " + offset_text(a, i);
    const int w = text_width(label, st);
    const int off = static_cast<int>(st.radius) + 3;
    int x = cvRound(q.x) + off, y = cvRound(q.y) - off;
    if (x + w > img.cols - 2) x = cvRound(q.x) - off - w;  // keep it inside the picture
    if (y < st.line_h) y = cvRound(q.y) + off + st.line_h - 4;
    put(img, label, {x, y}, state_colour(a.states[i]), st);
  }

  draw_marks(img, a, map, st.radius, st.thickness);
}

}  // namespace

OverlayStatus draw_frame(const cv::Mat& frame, const FrameAnnotation& a, cv::Mat& out) noexcept {
  try {
    const OverlayStatus s = check_image(frame);
    if (s != OverlayStatus::ok) return s;
    cv::Mat img;
    to_bgr(frame, img);
    draw_on(img, a, 1.0);
    out = img;
    return OverlayStatus::ok;
  } catch (...) {
    return OverlayStatus::internal_error;
  }
}

cv::Point2d crop_position(const cv::Point2d& p, const cv::Point2d& centre, int radius, int zoom) noexcept {
  const cv::Point2d origin(std::round(centre.x) - radius, std::round(centre.y) - radius);
  return (p - origin) * zoom + cv::Point2d((zoom - 1) / 2.0, (zoom - 1) / 2.0);
}

OverlayStatus zoom_crop(const cv::Mat& frame, const cv::Point2d& centre, int radius, int zoom, cv::Mat& out) noexcept {
  try {
    const OverlayStatus s = check_image(frame);
    if (s != OverlayStatus::ok) return s;
    if (radius < 1 || radius > 512 || zoom < 1 || zoom > 32) return OverlayStatus::bad_argument;
    const int side = 2 * radius + 1;
    cv::Mat crop(side, side, CV_8UC3, overlay_colour::outside);
    if (drawable(centre)) {
      const cv::Rect want(static_cast<int>(std::round(centre.x)) - radius, static_cast<int>(std::round(centre.y)) - radius,
                          side, side);
      const cv::Rect have = want & cv::Rect(0, 0, frame.cols, frame.rows);
      if (have.area() > 0) {
        cv::Mat part;
        to_bgr(frame(have), part);
        part.copyTo(crop(have - want.tl()));
      }
    }
    cv::resize(crop, out, cv::Size(side * zoom, side * zoom), 0, 0, cv::INTER_NEAREST_EXACT);
    return OverlayStatus::ok;
  } catch (...) {
    return OverlayStatus::internal_error;
  }
}

const char* describe_overlay_options(const ContactSheetOptions& o) noexcept {
  if (o.columns < 1 || o.columns > 64) return "columns must be in [1, 64]";
  if (o.crop_radius < 1 || o.crop_radius > 200) return "crop_radius must be in [1, 200]";
  if (o.zoom < 1 || o.zoom > 16) return "zoom must be in [1, 16]";
  if (o.max_header_width < 64 || o.max_header_width > 16384) return "max_header_width must be in [64, 16384]";
  return "";
}

namespace {

/// One grid panel: each point's crop and three lines of text.
std::vector<cv::Rect> draw_panel(cv::Mat& sheet, cv::Point at, const cv::Mat& frame, const FrameAnnotation& a,
                                 const ContactSheetOptions& o, const Style& st, int border, int gap, int pad,
                                 int cell_w) {
  std::vector<cv::Rect> where(numbered(a));
  const int side = (2 * o.crop_radius + 1) * o.zoom;
  const double ring = std::max(6.0, 2.5 * o.zoom);
  for (std::size_t j = 0; j < numbered(a); ++j) {
    cv::Mat crop;
    zoom_crop(frame, a.points[j], o.crop_radius, o.zoom, crop);
    const cv::Point2d centre = a.points[j];
    const auto map = [&](const cv::Point2d& q) { return crop_position(q, centre, o.crop_radius, o.zoom); };
    if (drawable(centre)) draw_marks(crop, a, map, ring, 1, /*segment=*/false);  // crops show pixels, not the pair
    else put(crop, "no position", {4, side / 2}, overlay_colour::lost, st);
    put(crop, std::string(1, char('1' + j)), {3, st.line_h - 4}, state_colour(a.states[j]), st);
    const cv::Point tl(at.x + pad + static_cast<int>(j) * (side + 2 * border + gap), at.y + pad);
    cv::rectangle(sheet, cv::Rect(tl.x, tl.y, side + 2 * border, side + 2 * border), state_colour(a.states[j]), cv::FILLED);
    where[j] = cv::Rect(tl.x + border, tl.y + border, side, side);
    crop.copyTo(sheet(where[j]));
  }
  int y = at.y + pad + side + 2 * border + st.line_h;
  std::string head = a.frame >= 0 ? "frame " + std::to_string(a.frame) : std::string("frame ?");
  if (!a.status.empty()) head += ": " + a.status;
  const bool ok = a.status.empty() || a.status == "ok";
  for (const Line& l : wrap(head, ok ? kText : overlay_colour::lost, cell_w - 2 * pad, st)) {
    put_line(sheet, l, {at.x + pad, y}, st);
    y += st.line_h;
  }
  put_line(sheet, states_line(a), {at.x + pad, y}, st);
  y += st.line_h;
  put(sheet, altitude_text(a), {at.x + pad, y}, kText, st, false);
  return where;
}

}  // namespace

OverlayStatus contact_sheet(const std::vector<cv::Mat>& frames, const std::vector<FrameAnnotation>& annotations,
                            const std::vector<std::string>& notes, const ContactSheetOptions& o,
                            cv::Mat& out, ContactSheetLayout* layout) noexcept {
  try {
    if (frames.empty() || frames.size() != annotations.size()) return OverlayStatus::bad_argument;
    if (describe_overlay_options(o)[0] != '\0') return OverlayStatus::bad_argument;
    for (const cv::Mat& f : frames) {
      const OverlayStatus s = check_image(f);
      if (s != OverlayStatus::ok) return s;
    }
    Style st;  // the sheet's own text size, whatever the frames' size
    st.font = 0.45;
    st.font_thickness = 1;
    st.line_h = Style::text_height(st) + 5;
    const int pad = 6, border = 2, gap = 8;
    const int side = (2 * o.crop_radius + 1) * o.zoom;

    // Header: the first frame (shrunk to max_header_width) and the legend beside it.
    const cv::Mat& f0 = frames[0];
    const FrameAnnotation& a0 = annotations[0];
    const double scale = f0.cols > o.max_header_width ? double(o.max_header_width) / f0.cols : 1.0;
    cv::Mat head;
    to_bgr(f0, head);
    if (scale < 1.0) cv::resize(head, head, cv::Size(), scale, scale, cv::INTER_AREA);
    draw_on(head, a0, scale);

    std::vector<Line> legend;
    legend.push_back({{"click: ", kText}, {"magenta cross", overlay_colour::click},
                      {"   tracked: circle, by state:", kText}});
    legend.push_back({{"  tracking", overlay_colour::tracking}, {"  reacquired", overlay_colour::reacquired},
                      {"  lost", overlay_colour::lost}});
    for (std::size_t i = 0; i < 2; ++i) {
      const cv::Scalar& c = state_colour(a0.states[i]);
      if (has_click(a0, i)) {
        legend.push_back({{"P" + std::to_string(i + 1) + fmt(" click (%.1f, %.1f)", a0.clicks[i].x, a0.clicks[i].y), kText},
                          {fmt(" -> tracked (%.1f, %.1f):", a0.points[i].x, a0.points[i].y), kText}});
        legend.push_back({{"    offset " + offset_text(a0, i), c}});
      } else {
        legend.push_back({{"P" + std::to_string(i + 1) + fmt(" tracked (%.1f, %.1f)", a0.points[i].x, a0.points[i].y), c},
                          {"  (no click given)", kText}});
      }
    }
    for (const std::string& n : notes) legend.push_back({{n, kText}});
    const std::string side_px = std::to_string(2 * o.crop_radius + 1);
    legend.push_back({{"crops: " + side_px + "x" + side_px + " px around each tracked point, x" + std::to_string(o.zoom) +
                           " nearest-neighbour",
                       kText}});
    legend.push_back({{numbered(a0) > 2 ? "(P1 .. P" + std::to_string(numbered(a0)) + " left to right; border = state)"
                                     : std::string("(P1 left, P2 right; border = state)"),
                       kText}});
    if (scale < 1.0) legend.push_back({{fmt("first frame shown at %.2fx", scale), kText}});
    int legend_w = 0;
    for (const Line& l : legend) legend_w = std::max(legend_w, line_width(l, st));
    const int legend_h = static_cast<int>(legend.size()) * st.line_h + pad;
    const int header_h = std::max(head.rows, legend_h) + 2 * pad;

    // Grid of panels.
    const int n = static_cast<int>(frames.size());
    const int cols = std::min(o.columns, n);
    const int rows = (n + cols - 1) / cols;
    std::size_t most = 2;  // points per panel: the crops side by side
    for (const FrameAnnotation& a : annotations) most = std::max(most, numbered(a));
    const int cell_w = std::max(int(most) * (side + 2 * border + gap) - gap + 2 * pad, 230);
    const int cell_h = 2 * pad + side + 2 * border + 4 * st.line_h + 4;
    const int width = std::max(cols * cell_w, head.cols + legend_w + 4 * pad);
    cv::Mat sheet(header_h + rows * cell_h, width, CV_8UC3, kBackground);
    head.copyTo(sheet(cv::Rect(pad, pad, head.cols, head.rows)));
    for (std::size_t k = 0; k < legend.size(); ++k)
      put_line(sheet, legend[k], {head.cols + 3 * pad, pad + static_cast<int>(k + 1) * st.line_h}, st);
    ContactSheetLayout where;
    where.header = cv::Rect(pad, pad, head.cols, head.rows);
    where.header_scale = scale;
    for (int i = 0; i < n; ++i) {
      const cv::Point at((i % cols) * cell_w, header_h + (i / cols) * cell_h);
      where.crops.push_back(draw_panel(sheet, at, frames[static_cast<std::size_t>(i)],
                                       annotations[static_cast<std::size_t>(i)], o, st, border, gap, pad, cell_w));
    }
    out = sheet;
    if (layout != nullptr) *layout = std::move(where);
    return OverlayStatus::ok;
  } catch (...) {
    return OverlayStatus::internal_error;
  }
}

// ---- OverlayWriter --------------------------------------------------------------------------

OverlayWriter::~OverlayWriter() { close(); }

OverlayStatus OverlayWriter::open(const std::string& stem, double fps, cv::Size size,
                                  const OverlayWriterOptions& options) noexcept {
  try {
    close();
    output_ = OverlayOutput::none;
    path_.clear();
    codec_.clear();
    frames_ = 0;
    if (!(std::isfinite(fps) && fps > 0.0) || size.width <= 0 || size.height <= 0 || stem.empty())
      return OverlayStatus::bad_argument;
    for (const std::string& c : options.codecs)
      if (c.size() != 4) return OverlayStatus::bad_argument;
    namespace fs = std::filesystem;
    // Backends that cannot write a codec log several lines each; the caller reports one.
    struct Quiet {
      cv::utils::logging::LogLevel was = cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
      ~Quiet() { cv::utils::logging::setLogLevel(was); }
    } quiet;
    for (const std::string& c : options.codecs) {
      const std::string path = stem + (c == "mp4v" ? ".mp4" : ".avi");
      bool opened = false;
      try {
        opened = video_.open(path, cv::VideoWriter::fourcc(c[0], c[1], c[2], c[3]), fps, size, true) &&
                 video_.isOpened();
      } catch (const cv::Exception&) {
        opened = false;
      }
      if (opened) {
        output_ = OverlayOutput::video;
        path_ = path;
        codec_ = c;
        size_ = size;
        open_ = true;
        return OverlayStatus::ok;
      }
      video_.release();
      std::error_code ec;  // a backend that failed may leave an empty file behind
      if (fs::is_regular_file(path, ec) && fs::file_size(path, ec) == 0) fs::remove(path, ec);
    }
    if (options.png_fallback) {
      std::error_code ec;
      fs::create_directories(stem, ec);
      if (fs::is_directory(stem, ec)) {
        output_ = OverlayOutput::png_folder;
        path_ = stem;
        codec_ = "png";
        size_ = size;
        open_ = true;
        return OverlayStatus::ok;
      }
    }
    return OverlayStatus::cannot_write;
  } catch (...) {
    return OverlayStatus::internal_error;
  }
}

OverlayStatus OverlayWriter::write(const cv::Mat& frame) noexcept {
  try {
    if (!open_) return OverlayStatus::not_open;
    const OverlayStatus s = check_image(frame);
    if (s != OverlayStatus::ok) return s;
    if (frame.size() != size_) return OverlayStatus::frame_size_changed;
    const cv::Mat* img = &frame;
    if (frame.channels() == 1) {
      cv::cvtColor(frame, bgr_, cv::COLOR_GRAY2BGR);
      img = &bgr_;
    }
    if (output_ == OverlayOutput::video) {
      video_.write(*img);
    } else {
      char name[32];
      std::snprintf(name, sizeof name, "/%06ld.png", frames_);
      if (!cv::imwrite(path_ + name, *img)) return OverlayStatus::cannot_write;
    }
    ++frames_;
    return OverlayStatus::ok;
  } catch (...) {
    return OverlayStatus::internal_error;
  }
}

void OverlayWriter::close() noexcept {
  try {
    if (video_.isOpened()) video_.release();
  } catch (...) {
  }
  open_ = false;
}

}  // namespace relalt

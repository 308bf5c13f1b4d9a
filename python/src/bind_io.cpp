// Input for `relalt run`: frames from a video file (anything cv::VideoCapture reads) or from a
// folder of images (sorted by name), and intrinsics from the YAML/XML that OpenCV's calibration
// writes (camera_matrix, distortion_coefficients; cv::FileStorage). cv2 is not a runtime
// dependency of the package, so this reading is done here.
#include <pybind11/stl.h>

#include <algorithm>
#include <cctype>
#include <condition_variable>
#include <deque>
#include <exception>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <opencv2/videoio/registry.hpp>

#include "common.hpp"
#include "linkage.hpp"
#include "relalt/camera.hpp"

namespace relalt::bind {

namespace {

namespace fs = std::filesystem;

// The registry lists every backend OpenCV knows, plugins it could not load included: keep the
// ones that are there.
std::vector<std::string> backend_names(const std::vector<cv::VideoCaptureAPIs>& apis) {
  std::vector<std::string> names;
  for (auto api : apis)
    if (cv::videoio_registry::hasBackend(api)) names.push_back(cv::videoio_registry::getBackendName(api));
  return names;
}

// The self-contained wheel's OpenCV has no ffmpeg/GStreamer (docs/wheel.md): only its built-in
// MJPEG AVI reader and image folders, so a failure there says how to convert the video.
std::string cannot_open_video(const std::string& path) {
  using cv::videoio_registry::hasBackend;
  if (hasBackend(cv::CAP_FFMPEG) || hasBackend(cv::CAP_GSTREAMER)) return "cannot open video " + path;
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  if (ext == ".avi")  // the one container this build reads: the file itself is the problem
    return "cannot open video " + path + ": OpenCV's own MJPEG reader (this relalt build has no ffmpeg) cannot "
           "read it: cut short or damaged (no AVI index), or not MJPEG inside; re-encode it, e.g. `ffmpeg -i " +
           path + " -c:v mjpeg -q:v 2 video.avi`, or use a folder of PNGs";
  return "cannot open video " + path + ": this relalt build reads only MJPEG .avi videos and image folders "
         "(no ffmpeg); convert it, e.g. `ffmpeg -i " + path + " -c:v mjpeg -q:v 2 video.avi` or to a folder of PNGs";
}

// Decoding runs on one worker thread, a frame or two ahead of the caller, so that decoding frame
// k+1 overlaps the caller's work on frame k (the decoder is most of a run's time at 1080p and 4K).
// The worker never touches Python; what it hands over is the grey frame itself (no copy): the
// numpy array owns it.
class FrameSource {
 public:
  explicit FrameSource(const std::string& path) : path_(path) {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw py::value_error("no such file or folder: " + path);
    if (fs::is_directory(path, ec)) {
      static const std::vector<std::string> exts = {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm"};
      for (const auto& e : fs::directory_iterator(path)) {
        if (!e.is_regular_file()) continue;
        std::string ext = e.path().extension().string();
        std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
        if (std::find(exts.begin(), exts.end(), ext) != exts.end()) files_.push_back(e.path().string());
      }
      std::sort(files_.begin(), files_.end());
      if (files_.empty()) throw py::value_error("no images (.png, .jpg, ...) in folder " + path);
      folder_ = true;
    } else {
      if (!cap_.open(path) || !cap_.isOpened()) throw py::value_error(cannot_open_video(path));
      fps_ = cap_.get(cv::CAP_PROP_FPS);
      const double n = cap_.get(cv::CAP_PROP_FRAME_COUNT);
      count_ = n > 0 ? static_cast<long>(n) : -1;
    }
  }

  FrameSource(const FrameSource&) = delete;
  FrameSource& operator=(const FrameSource&) = delete;
  ~FrameSource() { close(); }

  /// Next frame as grey uint8 (H, W), or None at the end.
  py::object next() {
    cv::Mat img;
    std::exception_ptr err;
    {
      py::gil_scoped_release nogil;
      std::unique_lock<std::mutex> lock(m_);
      if (!started_ && !closed_) {
        started_ = true;
        worker_ = std::thread([this] { work(); });
      }
      ready_.wait(lock, [this] { return !queue_.empty() || ended_ || closed_; });
      if (!queue_.empty()) {
        img = std::move(queue_.front());
        queue_.pop_front();
        space_.notify_one();
      } else {
        err = error_;  // raised at every read after it, as the frame it concerns is never passed
      }
    }
    if (err) std::rethrow_exception(err);
    if (img.empty()) return py::none();
    ++index_;
    // The array owns the Mat (its reference keeps the pixels alive): no copy of the frame.
    auto* owner = new cv::Mat(std::move(img));
    py::capsule base(owner, [](void* p) { delete static_cast<cv::Mat*>(p); });
    return py::array_t<std::uint8_t>({owner->rows, owner->cols}, {static_cast<py::ssize_t>(owner->step[0]), py::ssize_t{1}},
                                     owner->data, base);
  }

  /// Stops the worker and releases the file; read() is None afterwards. Idempotent.
  void close() {
    {
      std::lock_guard<std::mutex> lock(m_);
      closed_ = true;
      queue_.clear();
    }
    space_.notify_all();
    ready_.notify_all();
    if (worker_.joinable()) {
      // The worker takes no GIL, but its current decode may take a while: let other Python
      // threads run meanwhile (when called from Python, where a GIL is held).
      if (PyGILState_Check()) {
        py::gil_scoped_release nogil;
        worker_.join();
      } else {
        worker_.join();
      }
    }
    if (cap_.isOpened()) cap_.release();
  }

  bool folder() const { return folder_; }
  double fps() const { return fps_; }
  long count() const { return folder_ ? static_cast<long>(files_.size()) : count_; }
  long index() const { return index_; }
  const std::vector<std::string>& files() const { return files_; }

 private:
  // Two frames ahead at most: enough to keep the decoder busy while the caller works, and at 4K
  // grey 8 MB each.
  static constexpr std::size_t kAhead = 2;

  void work() {
    cv::Mat raw;  // the decoder's buffer, reused from frame to frame
    std::size_t next_file = 0;
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(m_);
        space_.wait(lock, [this] { return queue_.size() < kAhead || closed_; });
        if (closed_) return;
      }
      cv::Mat img;
      std::exception_ptr err;
      try {
        img = decode(raw, next_file);
      } catch (...) {
        err = std::current_exception();
      }
      std::lock_guard<std::mutex> lock(m_);
      if (closed_) return;
      if (img.empty()) {
        ended_ = true;
        error_ = err;
        ready_.notify_all();
        return;
      }
      queue_.push_back(std::move(img));
      ready_.notify_all();
    }
  }

  // One frame, grey, continuous, in a buffer of its own (it leaves with the numpy array);
  // empty at the end. One colour conversion, straight from the decoder's BGR.
  cv::Mat decode(cv::Mat& raw, std::size_t& next_file) {
    cv::Mat img;
    if (folder_) {
      if (next_file >= files_.size()) return img;
      img = cv::imread(files_[next_file], cv::IMREAD_GRAYSCALE);
      if (img.empty()) throw py::value_error("cannot read image " + files_[next_file]);
      ++next_file;
    } else {
      if (!cap_.read(raw) || raw.empty()) return img;
      if (raw.channels() == 3) cv::cvtColor(raw, img, cv::COLOR_BGR2GRAY);
      else if (raw.channels() == 4) cv::cvtColor(raw, img, cv::COLOR_BGRA2GRAY);
      else img = raw.clone();
    }
    if (img.depth() != CV_8U) img.convertTo(img, CV_8U);
    if (img.channels() != 1) {  // an image whose decoder ignored IMREAD_GRAYSCALE: never a wrong shape
      cv::Mat g;
      cv::cvtColor(img, g, img.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
      img = g;
    }
    if (!img.isContinuous()) img = img.clone();
    return img;
  }

  std::string path_;
  bool folder_ = false;
  std::vector<std::string> files_;
  cv::VideoCapture cap_;  // used by the worker only, once it has started
  double fps_ = 0.0;
  long count_ = -1;
  long index_ = 0;  // frames handed to the caller

  std::mutex m_;
  std::condition_variable ready_;  // a frame, the end or close
  std::condition_variable space_;   // space in the queue, or close
  std::deque<cv::Mat> queue_;
  std::thread worker_;
  bool started_ = false, ended_ = false, closed_ = false;
  std::exception_ptr error_;
};

Intrinsics read_intrinsics(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw py::value_error("no such file: " + path);
  cv::FileStorage f;
  try {
    f.open(path, cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw py::value_error("cannot parse " + path + " as OpenCV YAML/XML");
  }
  if (!f.isOpened()) throw py::value_error("cannot parse " + path + " as OpenCV YAML/XML");
  cv::Mat K, D;
  try {
    f["camera_matrix"] >> K;
    f["distortion_coefficients"] >> D;
  } catch (const cv::Exception&) {
    throw py::value_error(path + ": camera_matrix / distortion_coefficients are not matrices");
  }
  if (K.empty()) throw py::value_error(path + ": no camera_matrix (a 3x3 matrix, as OpenCV's calibration writes)");
  if (K.rows != 3 || K.cols != 3) throw py::value_error(path + ": camera_matrix must be 3x3");
  K.convertTo(K, CV_64F);
  Intrinsics I;
  I.fx = K.at<double>(0, 0);
  I.fy = K.at<double>(1, 1);
  I.cx = K.at<double>(0, 2);
  I.cy = K.at<double>(1, 2);
  if (!D.empty()) {
    D.convertTo(D, CV_64F);
    D = D.reshape(1, 1);
    if (D.cols > 5) {
      for (int j = 5; j < D.cols; ++j)
        if (D.at<double>(0, j) != 0.0)
          throw py::value_error(path + ": distortion_coefficients beyond k3 (rational/thin-prism models) are not supported");
    }
    for (int j = 0; j < std::min(5, D.cols); ++j) I.distortion[static_cast<std::size_t>(j)] = D.at<double>(0, j);
  }
  if (!I.valid()) throw py::value_error(path + ": camera_matrix has a non-positive or non-finite focal length");
  return I;
}

}  // namespace

void bind_io(py::module_& m) {
  py::class_<FrameSource>(m, "FrameSource",
                          "Frames of a video file (cv::VideoCapture) or of a folder of images (sorted by "
                          "name), as grey uint8 (H, W) arrays. ValueError when it cannot be opened.")
      .def(py::init<const std::string&>(), py::arg("path"))
      .def("read", [](FrameSource& s) { return typed::OptImage(s.next()); },
           "The next frame, or None at the end (decoded ahead on a thread of its own).")
      .def("close", &FrameSource::close, "Stops decoding and releases the file (read() is None afterwards).")
      .def_property_readonly("is_folder", &FrameSource::folder)
      .def_property_readonly("fps", &FrameSource::fps, "the video's frame rate (0 for a folder or unknown)")
      .def_property_readonly("count", &FrameSource::count, "number of frames (-1 when the video does not say)")
      .def_property_readonly("index", &FrameSource::index, "frames read so far")
      .def_property_readonly("files", &FrameSource::files, "the image files of a folder, in order");
  m.def("read_intrinsics", &read_intrinsics, py::arg("path"),
        "Intrinsics from an OpenCV calibration file (YAML/XML with camera_matrix and "
        "distortion_coefficients (k1, k2, p1, p2[, k3])). ValueError naming the problem.");
  m.def("opencv_info", [] {
        py::dict d;
        d["version"] = cv::getVersionString();
        d["shared"] = opencv_linked_shared();
        d["video_readers"] = backend_names(cv::videoio_registry::getStreamBackends());
        d["video_writers"] = backend_names(cv::videoio_registry::getWriterBackends());
        return typed::OpenCVInfo(std::move(d));
      },
      "The OpenCV relalt._core was built with: {'version', 'shared' (False: linked statically, as in "
      "the wheel), 'video_readers', 'video_writers' (the backends' names, e.g. FFMPEG, CV_MJPEG; the "
      "wheel has only CV_MJPEG: docs/wheel.md)}.");
}

}  // namespace relalt::bind

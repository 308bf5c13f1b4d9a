#include "apriltag_search.hpp"

#ifdef RELALT_WITH_APRILTAG

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h11.h>
}

namespace relalt::detail {
namespace {

struct Family {
  const char* name;
  apriltag_family_t* (*create)();
  void (*destroy)(apriltag_family_t*);
};

constexpr Family kFamilies[] = {{"apriltag_16h5", tag16h5_create, tag16h5_destroy},
                                {"apriltag_25h9", tag25h9_create, tag25h9_destroy},
                                {"apriltag_36h11", tag36h11_create, tag36h11_destroy}};
constexpr int kNumFamilies = static_cast<int>(sizeof(kFamilies) / sizeof(kFamilies[0]));

int family_index(const std::string& dictionary) noexcept {
  for (int k = 0; k < kNumFamilies; ++k)
    if (dictionary == kFamilies[k].name) return k;
  return -1;
}

/// One detector with one family: the library decodes every family added to a detector, so one
/// each keeps a search to the dictionary asked for.
class Detector {
 public:
  explicit Detector(const Family& f) : family_(f), fam_(f.create()), det_(apriltag_detector_create()) {
    // Two corrected bits: the library's recommended setting (larger tables correct more bits,
    // and accept more false positives).
    apriltag_detector_add_family_bits(det_, fam_, 2);
    det_->nthreads = 1;  // the caller's thread: the pipeline already runs a frame per core
    det_->quad_sigma = 0.0f;
    det_->refine_edges = true;
  }
  ~Detector() {
    apriltag_detector_destroy(det_);
    family_.destroy(fam_);
  }
  Detector(const Detector&) = delete;
  Detector& operator=(const Detector&) = delete;

  /// Every marker found, one per id: the most confident of equal ids (a second print of the same
  /// marker is the caller's to tell apart; the window search then works around this one).
  std::vector<std::pair<int, std::array<Vec2, 4>>> find_all(const cv::Mat& grey, double decimate, int min_contrast) {
    det_->quad_decimate = static_cast<float>(decimate);
    det_->qtp.min_white_black_diff = min_contrast;
    image_u8_t im{grey.cols, grey.rows, static_cast<int32_t>(grey.step[0]), const_cast<uint8_t*>(grey.ptr<uint8_t>())};
    zarray_t* found = apriltag_detector_detect(det_, &im);
    std::vector<std::pair<int, std::array<Vec2, 4>>> out;
    std::vector<float> margin;
    for (int k = 0; k < zarray_size(found); ++k) {
      apriltag_detection_t* d = nullptr;
      zarray_get(found, k, &d);
      std::size_t at = 0;
      while (at < out.size() && out[at].first != d->id) ++at;
      if (at < out.size() && d->decision_margin <= margin[at]) continue;
      if (at == out.size()) {
        out.emplace_back(d->id, std::array<Vec2, 4>{});
        margin.push_back(0.0f);
      }
      margin[at] = d->decision_margin;
      // The library's corners wrap the other way round, from the marker's top-right, with pixel
      // centres at +0.5 (checked on ViSP's AprilTag photo against its published corners).
      constexpr int kOrder[4] = {1, 0, 3, 2};
      for (int c = 0; c < 4; ++c)
        out[at].second[static_cast<std::size_t>(c)] = Vec2(d->p[kOrder[c]][0] - 0.5, d->p[kOrder[c]][1] - 0.5);
    }
    apriltag_detections_destroy(found);
    std::sort(out.begin(), out.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    return out;
  }

 private:
  const Family& family_;
  apriltag_family_t* fam_;
  apriltag_detector_t* det_;
};

}  // namespace

bool apriltag_library_available() noexcept { return true; }

const char* apriltag_library_version() noexcept { return RELALT_APRILTAG_VERSION; }

bool apriltag_library_decodes(const std::string& dictionary) noexcept { return family_index(dictionary) >= 0; }

std::vector<std::pair<int, std::array<Vec2, 4>>> apriltag_library_find_all(const cv::Mat& grey,
                                                                           const std::string& dictionary,
                                                                           double decimate, int min_contrast) {
  const int k = family_index(dictionary);
  if (k < 0 || grey.empty() || grey.type() != CV_8UC1 || !(decimate >= 1.0)) return {};
  thread_local std::unique_ptr<Detector> detectors[kNumFamilies];
  auto& det = detectors[k];
  if (!det) det = std::make_unique<Detector>(kFamilies[k]);
  return det->find_all(grey, decimate, min_contrast);
}

bool apriltag_library_find(const cv::Mat& grey, const std::string& dictionary, int id, double decimate,
                           int min_contrast, std::array<Vec2, 4>* corners) {
  if (corners == nullptr) return false;
  for (const auto& [found_id, c] : apriltag_library_find_all(grey, dictionary, decimate, min_contrast))
    if (found_id == id) {
      *corners = c;
      return true;
    }
  return false;
}

}  // namespace relalt::detail

#else  // built without the library

namespace relalt::detail {

bool apriltag_library_available() noexcept { return false; }
const char* apriltag_library_version() noexcept { return ""; }
bool apriltag_library_decodes(const std::string&) noexcept { return false; }
bool apriltag_library_find(const cv::Mat&, const std::string&, int, double, int, std::array<Vec2, 4>*) { return false; }
std::vector<std::pair<int, std::array<Vec2, 4>>> apriltag_library_find_all(const cv::Mat&, const std::string&, double, int) {
  return {};
}

}  // namespace relalt::detail

#endif

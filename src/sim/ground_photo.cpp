// The ground photograph's lookup (ground_photo.hpp).
#include "ground_photo.hpp"

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

namespace relalt::sim::detail {

namespace {

/// The path of `file` in the ground-photograph search path (sim.hpp, scenario()), or "" with
/// the directories searched in *searched.
std::string find_photo(const std::string& file, std::string* searched) {
  std::vector<std::string> dirs;
  if (const char* d = std::getenv("RELALT_SIM_DATA")) {
    dirs.emplace_back(d);  // only there: a test (or a user) can point it at an empty folder
  } else {
    if (const char* o = std::getenv("OPENCV_SAMPLES_DATA_PATH")) dirs.emplace_back(o);
    dirs.emplace_back("/usr/share/doc/opencv-doc/examples/data");
    dirs.emplace_back("/usr/share/opencv4/samples/data");
  }
  searched->clear();
  for (const std::string& d : dirs) {
    const std::string path = d + "/" + file;
    if (std::ifstream(path).good()) return path;
    *searched += (searched->empty() ? "" : ", ") + d;
  }
  return "";
}

}  // namespace


void use_ground_photo(Scenario& s) {
  // aero1.jpg is an oblique view from ~1 km (its own scale is ~1 m/px, far too coarse for a
  // camera that resolves 3 cm at 50 m: the frame would span ~60 of its pixels). Laid at
  // 0.1 m/px it is a real-world texture ~3 footprints per texel (the ground a little soft),
  // covering 64 m × 48 m per copy, so a frame holds about one mirrored period and no repeats.
  constexpr double kGsd = 0.1;
  std::string searched;
  const std::string path = find_photo("aero1.jpg", &searched);
  cv::Mat img;
  if (!path.empty()) img = cv::imread(path, cv::IMREAD_COLOR);
  if (img.empty()) {
    s.note = path.empty() ? "ground: procedural (aero1.jpg not found in " + searched +
                                "; install Debian's opencv-doc for the aerial photograph)"
                          : "ground: procedural (" + path + " could not be read)";
    return;
  }
  s.ground.image = img;
  s.ground.image_gsd = kGsd;
  s.ground.image_mirror = true;
  std::ostringstream os;
  os << "ground: aerial photograph " << path << " (" << img.cols << "x" << img.rows << ") at " << kGsd
     << " m/px, mirror-tiled";
  s.note = os.str();
}

}  // namespace relalt::sim::detail

// numpy uint8 image → cv::Mat header without a copy, shared by the tracker and pipeline bindings.
#pragma once

#include <opencv2/core.hpp>

#include "common.hpp"

namespace relalt::bind {

/// A cv::Mat header over a numpy uint8 image (no copy). TypeError for a non-uint8 array,
/// ValueError for a bad shape or a layout cv::Mat cannot describe. `keep` holds the array.
cv::Mat image_view(py::handle obj, const char* name, py::array* keep);

}  // namespace relalt::bind

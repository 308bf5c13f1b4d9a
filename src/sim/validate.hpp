// Internal to the simulator (src/sim/): the checks validate() makes, for the presets to share.
#pragma once

#include <opencv2/core.hpp>

namespace relalt::sim::detail {

/// std::invalid_argument unless `bits` are marker cells (TargetSpec::marker_bits).
void check_marker_bits(const cv::Mat& bits);

}  // namespace relalt::sim::detail

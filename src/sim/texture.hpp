// Internal to the simulator (src/sim/): the procedural ground texture and the road painted on it.
#pragma once

#include <cstdint>

#include <opencv2/core.hpp>

#include "relalt/sim.hpp"

namespace relalt::sim::detail {

/// Periodic pyrDown (texel j of the result centred on texel 2j of the source).
cv::Mat downsample_periodic(const cv::Mat& src);

/// Paints a road running north (a band of texel columns, wrapped east) on the N × M `tile`;
/// `base` (same size, 8-bit) gives the asphalt its faint texture.
void paint_road(cv::Mat& tile, const cv::Mat& base, double texel, const RoadSpec& r);

/// The procedural ground tile (GroundSpec::tile texels a side): multi-octave value noise and
/// sharp-edged shapes, the road painted on it when enabled.
cv::Mat procedural_ground(const GroundSpec& g, double texel, std::uint64_t seed);

}  // namespace relalt::sim::detail

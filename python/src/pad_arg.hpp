// A landing pad's arguments from Python (find_pad, PadTracker, estimate_pad, Pipeline's pad mode).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common.hpp"
#include "relalt/markers.hpp"
#include "relalt/pad.hpp"

namespace relalt::bind {

/// A dictionary name relalt knows, else ValueError naming `dictionary` with the known names.
std::string dictionary_arg(py::handle v);

/// ValueError naming the first id of `pad` beyond `dict`.
void check_pad_ids(const MarkerPad& pad, const std::string& dict);

/// find_pad()'s options from its keyword arguments; ValueError naming the bad one.
PadSearchOptions pad_options(py::handle min_side, py::handle edge_px);

/// (n_markers, 4, 2) corners [px] of a pad (a marker not found: all NaN) as PadCorners;
/// ValueError naming `name` for another shape or a marker partly NaN.
PadCorners pad_corners_arg(const MarkerPad& pad, py::handle corners, const char* name);

/// The corners of the markers found (n_markers, 4, 2) [px], NaN for the others (all of `c`'s
/// when every_marker).
py::array_t<double> pad_corners_array(const PadCorners& c, int n_markers, bool every_marker = false);

/// The indices of the bits set in `mask` below n (markers of a pad).
std::vector<int> marker_indices(std::uint32_t mask, int n);

}  // namespace relalt::bind

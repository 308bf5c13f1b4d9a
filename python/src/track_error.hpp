// relalt.TrackerError for a tracker that could not start, shared by Tracker.init and
// Pipeline.start so that both say the same thing: which point, why, and what to do instead.
#pragma once

#include <string>

#include "common.hpp"
#include "relalt/tracker.hpp"

namespace relalt::bind {

/// "point 0 (u=…, v=…) cannot be tracked: … ; the most trackable spot within 10 px is …" for
/// every refused point of a failed init() (`seeds` as given to it), or describe(status).
std::string init_failure(const TrackResult& r, const cv::Point2d& seed0, const cv::Point2d& seed1,
                         const TrackerOptions& o);

/// Raises relalt.TrackerError (a ValueError with .status and .result).
[[noreturn]] void raise_track(const TrackResult& r, const std::string& msg);

}  // namespace relalt::bind

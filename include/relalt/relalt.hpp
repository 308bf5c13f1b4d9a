// relalt/relalt.hpp — umbrella header: everything relalt offers.
//
// Conventions (docs/design.md, Conventions): metres, radians, seconds; NED local frame; FRD body; gimbal x along
// the optical axis with positive elevation down; OpenCV camera axes and pixels.
#pragma once

#include "relalt/estimator.hpp"  // the per-frame math (Eigen only)
#include "relalt/telemetry.hpp"
#include "relalt/sim.hpp"
#include "relalt/tracker.hpp"
#include "relalt/pipeline.hpp"

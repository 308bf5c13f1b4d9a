// relalt/relalt.hpp — umbrella header: everything relalt offers.
//
// Conventions (DESIGN §1): metres, radians, seconds; NED local frame; FRD body; gimbal x along
// the optical axis with positive elevation down; OpenCV camera axes and pixels.
#pragma once

#include "relalt/status.hpp"
#include "relalt/version.hpp"
#include "relalt/frames.hpp"
#include "relalt/camera.hpp"
#include "relalt/angles.hpp"
#include "relalt/altitude.hpp"
#include "relalt/localization.hpp"
#include "relalt/batch.hpp"
#include "relalt/paper.hpp"
#include "relalt/symmetric_eigen.hpp"
#include "relalt/uncertainty.hpp"
#include "relalt/shape.hpp"
#include "relalt/filter.hpp"
#include "relalt/telemetry.hpp"
#include "relalt/sim.hpp"
#include "relalt/tracker.hpp"
#include "relalt/pipeline.hpp"

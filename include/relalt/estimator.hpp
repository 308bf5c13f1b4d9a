// relalt/estimator.hpp — umbrella header of the estimator: the math a flight computer or a
// flight controller runs every frame, Eigen only (no OpenCV), no exceptions, no RTTI, no heap
// allocation after construction, no iostream, no static initializers.
//
// Conventions (docs/design.md, Conventions): metres, radians, seconds; NED local frame; FRD body; gimbal x along
// the optical axis with positive elevation down; OpenCV camera axes and pixels. Model: the
// target's two points at depths proportional to their unit-depth rays, h = l / ‖a − b‖ (the
// paper's Eqs. 9–13; Eq. 14 replaced: docs/design.md, The math).
//
// Header-only (target relalt::estimator): status, frames, camera, angles, altitude,
// localization, symmetric_eigen, uncertainty (+ uncertainty_types), paper. Compiled, still Eigen only
// (target relalt::estimator_full): shape (estimate_shape), pad (estimate_pad: a landing pad's
// markers), filter (TargetFilter), batch (estimate_batch). docs/onboard.md: ARM builds, PX4's flags, flash and stack figures.
#pragma once

#include "relalt/status.hpp"
#include "relalt/version.hpp"
#include "relalt/frames.hpp"
#include "relalt/camera.hpp"
#include "relalt/angles.hpp"
#include "relalt/altitude.hpp"
#include "relalt/localization.hpp"
#include "relalt/paper.hpp"
#include "relalt/symmetric_eigen.hpp"
#include "relalt/uncertainty.hpp"
#include "relalt/shape.hpp"
#include "relalt/pad.hpp"
#include "relalt/filter.hpp"
#include "relalt/batch.hpp"

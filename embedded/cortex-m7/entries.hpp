// entries.hpp — the estimator's three per-frame entry points as out-of-line functions.
//
// relalt::estimate() and relalt::estimate_with_uncertainty() are inline (header-only), so in a
// program they melt into their callers and have no symbol of their own to size or to walk a
// call graph from. These one-line forwarders (entries.cpp, noinline) give each a symbol, so
// that flash (nm) and worst-case stack (stack_report.py) are per entry point; the self-test
// and the cycle benchmark call exactly these. TargetFilter::update is out of line already
// (src/filter.cpp).
#pragma once

#include "relalt/filter.hpp"
#include "relalt/localization.hpp"
#include "relalt/uncertainty.hpp"

namespace relalt_m7 {

relalt::Estimate estimate(const relalt::Vec2& uv1, const relalt::Vec2& uv2,
                          const relalt::Intrinsics& K, const relalt::Mat3& C_cv, double length,
                          const relalt::Vec3& p_c_ned, const relalt::Vec3& n_ned) noexcept;

relalt::EstimateWithCovariance estimate_with_uncertainty(
    const relalt::Vec2& uv1, const relalt::Vec2& uv2, const relalt::Intrinsics& K,
    const relalt::Mat3& C_cv, double length, const relalt::NoiseModel& noise,
    const relalt::Vec3& p_c_ned, const relalt::Vec3& n_ned) noexcept;

}  // namespace relalt_m7

// entries.cpp — see entries.hpp. noinline: each must stay a symbol of its own.
#include "entries.hpp"

namespace relalt_m7 {

__attribute__((noinline)) relalt::Estimate estimate(const relalt::Vec2& uv1,
                                                    const relalt::Vec2& uv2,
                                                    const relalt::Intrinsics& K,
                                                    const relalt::Mat3& C_cv, double length,
                                                    const relalt::Vec3& p_c_ned,
                                                    const relalt::Vec3& n_ned) noexcept {
  return relalt::estimate(uv1, uv2, K, C_cv, length, p_c_ned, n_ned);
}

__attribute__((noinline)) relalt::EstimateWithCovariance estimate_with_uncertainty(
    const relalt::Vec2& uv1, const relalt::Vec2& uv2, const relalt::Intrinsics& K,
    const relalt::Mat3& C_cv, double length, const relalt::NoiseModel& noise,
    const relalt::Vec3& p_c_ned, const relalt::Vec3& n_ned) noexcept {
  return relalt::estimate_with_uncertainty(uv1, uv2, K, C_cv, length, noise, p_c_ned, n_ned);
}

}  // namespace relalt_m7

// relalt/batch.hpp — estimate() over N frames in one call (the Python batch API's loop).
//
// Plain arrays, row-major, so numpy buffers pass straight through:
//   pixels   N × 2 × 2   (frame, point, [u, v])
//   C_cv     N × 3 × 3   (row-major rotation NED → camera), or one shared: C_cv_stride = 0
//   length   N values, or one shared: length_stride = 0
//   camera   N × 3       (NED camera centre), one shared (camera_stride = 0), or null for the origin
// Outputs (any may be null): status N, altitude N, depths N × 2, points N × 2 × 3, centroid N × 3.
// A frame that fails gets its status and NaN in its numbers; the others are unaffected.
// The outputs must not overlap the inputs.
//
// Speed: frames are processed in blocks of 64 by estimate()'s own branch-free kernel
// (detail::kernel_scale / kernel_points in localization.hpp) in loops the compiler vectorizes;
// a frame the kernel cannot vouch for (failing, or near a threshold) is redone by estimate().
// So every status and number equals what estimate() returns for that frame, bit for bit.
// pixels, C_cv and length must point to that many doubles; a null one (with n > 0) fails every
// frame with Status::non_finite_input instead of reading through it.
#pragma once

#include <cstddef>

#include "relalt/localization.hpp"

namespace relalt {

struct BatchInput {
  std::size_t n = 0;
  const double* pixels = nullptr;
  const double* C_cv = nullptr;
  std::size_t C_cv_stride = 9;  ///< doubles between frames' matrices (0: one for all)
  const double* length = nullptr;
  std::size_t length_stride = 1;
  const double* camera_ned = nullptr;
  std::size_t camera_stride = 3;
  Vec3 plane_normal_ned = Vec3::UnitZ();
};

struct BatchOutput {
  Status* status = nullptr;
  double* altitude = nullptr;
  double* depths = nullptr;
  double* points_ned = nullptr;
  double* centroid_ned = nullptr;
};

void estimate_batch(const Intrinsics& K, const BatchInput& in, const BatchOutput& out,
                    const EstimateOptions& opt = {}) noexcept;

}  // namespace relalt

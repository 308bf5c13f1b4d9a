#include "relalt/batch.hpp"

namespace relalt {

void estimate_batch(const Intrinsics& K, const BatchInput& in, const BatchOutput& out,
                    const EstimateOptions& opt) noexcept {
  using RowMat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
  // A missing input array fails every frame rather than being read through.
  const bool missing = !(in.pixels && in.C_cv && in.length);
  for (std::size_t i = 0; i < in.n; ++i) {
    Estimate e;
    if (missing) {
      e = detail::failed(Status::non_finite_input);
    } else {
      const double* px = in.pixels + 4 * i;
      const Mat3 C_cv = Eigen::Map<const RowMat3>(in.C_cv + in.C_cv_stride * i);
      const double l = in.length[in.length_stride * i];
      const Vec3 p_c =
          in.camera_ned ? Vec3(Eigen::Map<const Vec3>(in.camera_ned + in.camera_stride * i)) : Vec3::Zero();
      e = estimate(Vec2(px[0], px[1]), Vec2(px[2], px[3]), K, C_cv, l, p_c, in.plane_normal_ned, opt);
    }
    if (out.status) out.status[i] = e.status;
    if (out.altitude) out.altitude[i] = e.altitude;
    if (out.depths) Eigen::Map<Vec2>(out.depths + 2 * i) = e.depths;
    if (out.points_ned)
      Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>>(out.points_ned + 6 * i) = e.points_ned;
    if (out.centroid_ned) Eigen::Map<Vec3>(out.centroid_ned + 3 * i) = e.centroid_ned;
  }
}

}  // namespace relalt

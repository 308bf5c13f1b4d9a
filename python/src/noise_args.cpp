#include "noise_args.hpp"

namespace relalt::bind {

void check_sigmas(const DArray& a, const char* name) {
  check_finite(a, name);
  for (py::ssize_t i = 0; i < a.size(); ++i)
    if (a.data()[i] < 0) throw py::value_error(std::string(name) + " must be >= 0");
}

Mat3 attitude_cov_arg(py::handle sigmas, const char* name, py::handle angles) {
  const DArray s = as_array(sigmas, name);
  if (!(s.ndim() == 1 && (s.shape(0) == 3 || s.shape(0) == 5)))
    throw py::value_error(std::string(name) + " must have shape (5,) (roll, pitch, yaw, azimuth, elevation) "
                          "or (3,) (roll, pitch, yaw), got " + shape_str(s));
  check_sigmas(s, name);
  const DArray a = as_array(angles, "angles");
  check_shape(a, "angles", {s.shape(0)});
  check_finite(a, "angles");
  Eigen::Matrix<double, 5, 1> sig = Eigen::Matrix<double, 5, 1>::Zero();
  double ang[5] = {0, 0, 0, 0, 0};
  for (py::ssize_t i = 0; i < s.shape(0); ++i) {
    sig(i) = s.data()[i];
    ang[i] = a.data()[i];
  }
  return attitude_cov_from_angles(ang[0], ang[1], ang[2], ang[3], ang[4], sig);
}

Mat3 cov3_arg(py::handle obj, const char* name) {
  const DArray a = as_array(obj, name);
  check_shape(a, name, {3, 3});
  check_finite(a, name);
  return covariance_arg<3>(name, a.data());
}

Mat3 attitude_noise_arg(py::handle attitude_cov, py::handle angle_sigmas, py::handle angles, bool* given) {
  if (!attitude_cov.is_none() && !angle_sigmas.is_none())
    throw py::value_error("give attitude_cov or angle_sigmas, not both");
  if (!attitude_cov.is_none()) {
    *given = true;
    if (!angles.is_none()) throw py::value_error("angles is only used with angle_sigmas");
    return cov3_arg(attitude_cov, "attitude_cov");
  }
  if (!angle_sigmas.is_none()) {
    *given = true;
    if (angles.is_none())
      throw py::value_error("angle_sigmas needs angles=(roll, pitch, yaw[, azimuth, elevation]) [rad]");
    return attitude_cov_arg(angle_sigmas, "angle_sigmas", angles);
  }
  if (!angles.is_none()) throw py::value_error("angles is only used with angle_sigmas");
  return Mat3::Zero();
}

}  // namespace relalt::bind

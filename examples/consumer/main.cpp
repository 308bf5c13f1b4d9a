// The README's C++ example: a nadir camera 50 m above a 4.5 m car, heading 120°.
#include <relalt/relalt.hpp>

#include <cmath>
#include <cstdio>

int main() {
  using namespace relalt;
  const Intrinsics K{1400.0, 1400.0, 959.5, 539.5, {-0.08, 0.03, 0.0, 0.0, 0.0}};
  const double deg = 3.14159265358979323846 / 180.0;
  const Mat3 C_cv = camera_from_ned(/*roll*/ 2 * deg, /*pitch*/ -3 * deg, /*yaw*/ 120 * deg,
                                    /*azimuth*/ 0.0, /*elevation*/ 85 * deg);
  const Vec3 p_c(100.0, -20.0, -50.0);  // camera centre, NED [m]
  // Pixels of the car's front and rear, made here by projecting known points (a real program
  // gets them from the tracker).
  const Vec3 front(104.0, -18.0, 0.0), rear = front + Vec3(-4.5 * 0.6, 4.5 * 0.8, 0.0);
  Vec2 uv1, uv2;
  if (project(K, C_cv * (front - p_c), &uv1) != Status::ok ||
      project(K, C_cv * (rear - p_c), &uv2) != Status::ok)
    return 1;
  const Estimate e = estimate(uv1, uv2, K, C_cv, 4.5, p_c);
  if (e.status != Status::ok) {
    std::printf("estimate failed: %s\n", describe(e.status));
    return 1;
  }
  std::printf("relalt %s: h = %.6f m, car centre N %.3f E %.3f D %.3f\n", RELALT_VERSION_STRING,
              e.altitude, e.centroid_ned.x(), e.centroid_ned.y(), e.centroid_ned.z());
  return std::abs(e.altitude - 50.0) < 1e-9 ? 0 : 1;
}

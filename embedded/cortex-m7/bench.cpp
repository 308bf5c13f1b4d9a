// bench.cpp — one warm call of each entry point between markers, for the instruction count
// (cycles.py): QEMU traces every executed instruction (-singlestep -d exec,nochain), and the
// instructions between m7_mark(k) and m7_mark(k + 1) are the call's. No checks here: the
// self-test checks these very calls.
#include <cstdint>

#include "entries.hpp"
#include "semihost.h"

using relalt::Mat3;
using relalt::Vec2;
using relalt::Vec3;

// Not inlined, and not merged with anything: its address delimits the measured calls.
extern "C" __attribute__((noinline, used)) void m7_mark(int k) { __asm volatile("" : : "r"(k) : "memory"); }

// Results land here so that nothing is optimized away.
relalt::Estimate g_e;
relalt::EstimateWithCovariance g_r;
relalt::FilterUpdate g_u;

int main() {
  relalt::Intrinsics K;
  K.fx = 1400, K.fy = 1400, K.cx = 959.5, K.cy = 539.5;
  relalt::Intrinsics Kd = K;
  Kd.distortion = {-0.08, 0.03, 1e-4, -2e-4, 0.0};
  Mat3 C;  // 30° oblique, heading 0: rows = camera axes in NED
  const double c = 0.8660254037844386, s = 0.5;
  C << 0, 1, 0, -c, 0, s, s, 0, c;
  const Vec3 p(0, 0, -50);
  const Vec2 uv1(900, 600), uv2(1020, 610);
  relalt::NoiseModel nm = relalt::NoiseModel::pixels(0.5);
  nm.attitude_cov = Vec3(1e-6, 1e-6, 4e-6).asDiagonal();
  nm.length_sigma = 0.02;
  relalt::TargetFilter f;
  for (int warm = 0; warm < 2; ++warm) {  // the second round is the measured one
    m7_mark(0);
    g_e = relalt_m7::estimate(uv1, uv2, K, C, 4.5, p, Vec3::UnitZ());
    m7_mark(1);
    g_e = relalt_m7::estimate(uv1, uv2, Kd, C, 4.5, p, Vec3::UnitZ());
    m7_mark(2);
    ::new (static_cast<void*>(&g_r)) relalt::EstimateWithCovariance(
        relalt_m7::estimate_with_uncertainty(uv1, uv2, K, C, 4.5, nm, p, Vec3::UnitZ()));
    m7_mark(3);
    g_u = f.update(0.1 * (warm + 1), g_r.centroid_ned, g_r.centroid_cov);
    m7_mark(4);
  }
  sh_write0(g_e.status == relalt::Status::ok && g_u.status == relalt::Status::ok ? "bench: ok\n" : "bench: FAILED\n");
  return 0;
}

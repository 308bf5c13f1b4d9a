// fuzz/fuzz_input.hpp — turns a fuzzer's raw bytes into typed inputs, deterministically.
//
// Every scalar is read as a selector byte and a payload, so one byte string can reach typical
// values (most selectors), the IEEE corners (NaN, ±Inf, ±0, subnormals, DBL_MAX), any bit pattern,
// and magnitudes far outside the typical range:
//   selector   0..159  typical: lo + (hi − lo)·u/65535, u a 16-bit payload
//            160..199  a special value from kSpecial
//            200..229  raw: the next 8 bytes as a double (any bit pattern: NaN payloads, subnormals)
//            230..255  typical × 10^e, e = 2.5·(signed byte): magnitudes 1e−320 … 1e+318 and overflow
// When the bytes run out every read returns its default, so the empty input is a valid, ordinary
// scene: short inputs mutate one thing at a time away from it.
// Plain C++ (no libFuzzer header), so the same harnesses build as corpus replayers with gcc.
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>

#include "relalt/camera.hpp"

namespace relalt::fuzz {

inline constexpr double kSpecial[] = {
    0.0,
    -0.0,
    std::numeric_limits<double>::quiet_NaN(),
    std::numeric_limits<double>::infinity(),
    -std::numeric_limits<double>::infinity(),
    std::numeric_limits<double>::max(),
    -std::numeric_limits<double>::max(),
    std::numeric_limits<double>::min(),
    std::numeric_limits<double>::denorm_min(),
    -std::numeric_limits<double>::denorm_min(),
    std::numeric_limits<double>::epsilon(),
    1.0,
    -1.0,
    1e-300,
    1e300,
    -1e-300,
    1e-12,
    1e12,
    0.5,
    2.0,
    1e-6,     // the rotation tolerance and the horizon threshold
    1.000001,
    0.999999,
    1e-10,    // the coincidence threshold
    M_PI,
    M_PI / 2,
    -M_PI / 2,
    1e154,    // squares overflow just above this
    1e-154,   // squares underflow just below this
    -1e154,
};
inline constexpr std::size_t kNumSpecial = sizeof(kSpecial) / sizeof(kSpecial[0]);

class Input {
 public:
  Input(const std::uint8_t* data, std::size_t size) : p_(data), n_(size) {}

  std::size_t remaining() const { return n_; }

  std::uint8_t byte(std::uint8_t dflt = 0) {
    if (n_ == 0) return dflt;
    --n_;
    return *p_++;
  }

  bool flag(bool dflt = false) { return n_ == 0 ? dflt : (byte() & 1) != 0; }

  std::uint16_t u16() {
    const std::uint16_t lo = byte(), hi = byte();
    return static_cast<std::uint16_t>(lo | (hi << 8));
  }

  /// A scalar, typically in [lo, hi]; `dflt` when the input is exhausted.
  double scalar(double lo, double hi, double dflt) {
    if (n_ == 0) return dflt;
    const std::uint8_t s = byte();
    if (s < 160) return lo + (hi - lo) * (u16() / 65535.0);
    if (s < 200) return kSpecial[(s - 160u) % kNumSpecial];
    if (s < 230) {
      std::uint64_t bits = 0;
      for (int i = 0; i < 8; ++i) bits |= static_cast<std::uint64_t>(byte()) << (8 * i);
      double v;
      std::memcpy(&v, &bits, sizeof v);
      return v;
    }
    const double t = lo + (hi - lo) * (u16() / 65535.0);
    const int e = static_cast<std::int8_t>(byte());
    return t * std::pow(10.0, 2.5 * e);
  }

 private:
  const std::uint8_t* p_;
  std::size_t n_;
};

/// NaN-aware bitwise-equal comparison of doubles (batch == single).
inline bool same(double a, double b) {
  return (std::isnan(a) && std::isnan(b)) || std::memcmp(&a, &b, sizeof a) == 0;
}

/// Set by a harness: prints the decoded inputs of the current run when a property fails.
inline void (*g_dump)() = nullptr;

/// One line "K: fx=… dist=(…)" on stderr, for the harnesses' dump().
inline void print_intrinsics(const Intrinsics& K) {
  std::fprintf(stderr, "K: fx=%.17g fy=%.17g cx=%.17g cy=%.17g dist=(%.17g, %.17g, %.17g, %.17g, %.17g)\n",
               K.fx, K.fy, K.cx, K.cy, K.distortion[0], K.distortion[1], K.distortion[2],
               K.distortion[3], K.distortion[4]);
}

}  // namespace relalt::fuzz

/// A failed property: print it and the decoded inputs and abort, so libFuzzer (or the replayer)
/// records the input.
#define FUZZ_CHECK(cond)                                                                         \
  do {                                                                                           \
    if (!(cond)) {                                                                               \
      std::fprintf(stderr, "%s:%d: property failed: %s\n", __FILE__, __LINE__, #cond);          \
      if (::relalt::fuzz::g_dump) ::relalt::fuzz::g_dump();                                      \
      std::abort();                                                                              \
    }                                                                                            \
  } while (0)

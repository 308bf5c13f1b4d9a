// Internal to the simulator (src/sim/): portable counter-based random numbers. Every random
// quantity of a scenario is a function of (seed, stream, index), so a frame renders the same
// whatever was rendered before it, on every platform.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include "common.hpp"

namespace relalt::sim::detail {

inline std::uint64_t splitmix64(std::uint64_t x) noexcept {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// Stream identifiers: every random quantity has its own.
enum Stream : std::uint64_t {
  kSmooth = 1, kFrameJitter, kTelemetry, kImageNoise, kTexture, kShapes,
};

inline std::uint64_t hash3(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) noexcept {
  return splitmix64(splitmix64(splitmix64(seed) ^ (stream * 0xD1B54A32D192ED03ull)) ^ index);
}

inline double uniform01(std::uint64_t h) noexcept { return double(h >> 11) * 0x1.0p-53; }

/// Standard normal from two hashed counters (Box–Muller).
inline double gauss(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) noexcept {
  const double u1 = uniform01(hash3(seed, stream, 2 * index)) + 0x1.0p-54;
  const double u2 = uniform01(hash3(seed, stream, 2 * index + 1));
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

/// A small sequential generator for texture building (deterministic, portable).
struct Rng {
  std::uint64_t state;
  explicit Rng(std::uint64_t s) : state(splitmix64(s)) {}
  std::uint64_t next() noexcept { return splitmix64(state++); }
  double uniform() noexcept { return uniform01(next()); }
  double uniform(double a, double b) noexcept { return a + (b - a) * uniform(); }
};

/// Smooth bounded random function of time: Σ w_i sin(2π f_i t + φ_i), Σ w_i = 1, so |n(t)| <= 1,
/// frequencies in [0.25, 1] · fmax. Exact derivative.
struct Smooth {
  static constexpr int K = 4;
  std::array<double, K> w{}, om{}, ph{};
  Smooth() = default;
  Smooth(std::uint64_t seed, std::uint64_t id, double fmax) {
    double sum = 0.0;
    for (int i = 0; i < K; ++i) {
      const std::uint64_t b = 8 * id + 2 * static_cast<std::uint64_t>(i);
      w[i] = 0.5 + 0.5 * uniform01(hash3(seed, kSmooth, 4 * b));
      om[i] = 2.0 * kPi * fmax * (0.25 + 0.75 * uniform01(hash3(seed, kSmooth, 4 * b + 1)));
      ph[i] = 2.0 * kPi * uniform01(hash3(seed, kSmooth, 4 * b + 2));
      sum += w[i];
    }
    for (double& x : w) x /= sum;
  }
  double value(double t) const noexcept {
    double s = 0.0;
    for (int i = 0; i < K; ++i) s += w[i] * std::sin(om[i] * t + ph[i]);
    return s;
  }
  double deriv(double t) const noexcept {
    double s = 0.0;
    for (int i = 0; i < K; ++i) s += w[i] * om[i] * std::cos(om[i] * t + ph[i]);
    return s;
  }
};

}  // namespace relalt::sim::detail

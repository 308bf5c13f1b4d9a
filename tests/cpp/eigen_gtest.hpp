// EXPECT_EIGEN_NEAR for GoogleTest (after manif's test/eigen_gtest.h), and seeded random helpers.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <random>
#include <sstream>

namespace relalt::test {

template <typename A, typename B>
::testing::AssertionResult eigen_near(const char* ea, const char* eb, const char*,
                                      const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b,
                                      double tol) {
  if (a.rows() != b.rows() || a.cols() != b.cols())
    return ::testing::AssertionFailure() << ea << " and " << eb << " differ in size";
  const double err = (a - b).cwiseAbs().maxCoeff();
  if (err <= tol && a.allFinite() && b.allFinite()) return ::testing::AssertionSuccess();
  std::ostringstream os;
  os << ea << " vs " << eb << ": max |diff| = " << err << " > " << tol << "\n"
     << a << "\n--\n" << b;
  return ::testing::AssertionFailure() << os.str();
}

inline double deg(double d) { return d * M_PI / 180.0; }

/// Log-uniform draw in [lo, hi].
inline double log_uniform(std::mt19937_64& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(std::log(lo), std::log(hi));
  return std::exp(u(rng));
}

inline double uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

#ifdef RELALT_TEST_SLOW
constexpr int kMonteCarloDivisor = 4;
#else
constexpr int kMonteCarloDivisor = 1;
#endif
/// Monte Carlo trials: n, or n/4 in slow builds (RELALT_TEST_SLOW: sanitized, or cross-built and
/// run under qemu, ~20× slower). Sanitizers look for memory errors, the cross builds for
/// portability; the statistics are the same code and are checked in full on the host.
constexpr int mc_trials(int n) { return n / kMonteCarloDivisor; }
/// A statistical tolerance set for n trials, widened for mc_trials(n) (√4 = 2: the same number of
/// standard errors).
constexpr double mc_band(double tol) { return kMonteCarloDivisor == 1 ? tol : 2.0 * tol; }

/// A random covariance: A·Aᵀ of a random N×N matrix, of rank `rank` (<= N) and scale `scale`.
template <int N>
Eigen::Matrix<double, N, N> random_cov(std::mt19937_64& rng, int rank, double scale) {
  Eigen::Matrix<double, N, N> A = Eigen::Matrix<double, N, N>::Zero();
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < rank; ++j) A(i, j) = uniform(rng, -1, 1);
  return scale * A * A.transpose();
}

}  // namespace relalt::test

#define EXPECT_EIGEN_NEAR(a, b, tol) EXPECT_PRED_FORMAT3(::relalt::test::eigen_near, a, b, tol)
#define ASSERT_EIGEN_NEAR(a, b, tol) ASSERT_PRED_FORMAT3(::relalt::test::eigen_near, a, b, tol)

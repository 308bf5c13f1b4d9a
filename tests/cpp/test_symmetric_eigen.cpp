// symmetric_eigen.hpp (Jacobi) against OpenCV's cv::eigen, an independent implementation, and
// against matrices built from a known spectrum: sizes 1…28 (shape.cpp's largest), every rank,
// scales 1e-12…1e6, and the corners (diagonal, equal diagonal, huge ratios, non-finite).
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "eigen_gtest.hpp"
#include "relalt/symmetric_eigen.hpp"
#include "relalt/uncertainty.hpp"

#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

using namespace relalt;

namespace {

using MatX = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 28, 28>;

std::vector<double> sorted_diagonal(const MatX& D) {
  std::vector<double> v;
  for (Eigen::Index k = 0; k < D.rows(); ++k) v.push_back(D(k, k));
  std::sort(v.begin(), v.end());
  return v;
}

/// Q·diag(lam)·Qᵀ with Q orthogonal from OpenCV's SVD of a random matrix (a second construction).
MatX from_spectrum(std::mt19937_64& rng, const std::vector<double>& lam) {
  const int n = static_cast<int>(lam.size());
  cv::Mat R(n, n, CV_64F), w, u, vt;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) R.at<double>(i, j) = test::uniform(rng, -1, 1);
  cv::SVD::compute(R, w, u, vt);
  MatX Q(n, n);
  cv::cv2eigen(u, Q);
  MatX L = MatX::Zero(n, n);
  for (int i = 0; i < n; ++i) L(i, i) = lam[static_cast<std::size_t>(i)];
  MatX A = Q * L * Q.transpose();
  return 0.5 * (A + A.transpose());
}

}  // namespace

TEST(SymmetricEigen, AgreesWithOpenCVAndReconstructsAtRandomSymmetricMatrices) {
  std::mt19937_64 rng(77);
  for (int trial = 0; trial < 600; ++trial) {
    const int n = 1 + trial % 28;
    const double scale = test::log_uniform(rng, 1e-12, 1e6);
    MatX A(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = i; j < n; ++j) A(i, j) = A(j, i) = scale * test::uniform(rng, -1, 1);
    MatX D = A, V(n, n);
    ASSERT_TRUE(symmetric_eigen(D, &V)) << "n " << n;
    const double norm = A.norm();
    // Orthogonal V, A = V·Λ·Vᵀ, Λ diagonal.
    EXPECT_LT((V.transpose() * V - MatX::Identity(n, n)).cwiseAbs().maxCoeff(), 1e-13) << "n " << n;
    MatX L = MatX::Zero(n, n);
    L.diagonal() = D.diagonal();
    EXPECT_LT((V * L * V.transpose() - A).cwiseAbs().maxCoeff(), 1e-13 * norm) << "n " << n;
    EXPECT_LT((D - L).cwiseAbs().maxCoeff(), 1e-15 * norm) << "n " << n;
    cv::Mat m, lam;
    cv::eigen2cv(A, m);
    ASSERT_TRUE(cv::eigen(m, lam));
    std::vector<double> ref(lam.begin<double>(), lam.end<double>());
    std::sort(ref.begin(), ref.end());
    const std::vector<double> got = sorted_diagonal(D);
    for (int k = 0; k < n; ++k) ASSERT_NEAR(got[k], ref[k], 1e-13 * norm) << "n " << n << " k " << k;
  }
}

TEST(SymmetricEigen, SemiDefiniteMatricesKeepTheirZeroAndTinyEigenvalues) {
  // A known spectrum with zeros (rank-deficient covariances) and values down to 1e-9 of the
  // largest: the small eigenvalues come out to ~eps·‖A‖, neither negative beyond that nor lost.
  std::mt19937_64 rng(78);
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 2 + trial % 27;
    const int rank = static_cast<int>(rng() % static_cast<unsigned>(n + 1));
    std::vector<double> lam(static_cast<std::size_t>(n), 0.0);
    for (int k = 0; k < rank; ++k) lam[static_cast<std::size_t>(k)] = test::log_uniform(rng, 1e-9, 1.0);
    const MatX A = from_spectrum(rng, lam);
    MatX D = A;
    ASSERT_TRUE(symmetric_eigen(D));
    std::sort(lam.begin(), lam.end());
    const std::vector<double> got = sorted_diagonal(D);
    for (int k = 0; k < n; ++k)
      ASSERT_NEAR(got[k], lam[static_cast<std::size_t>(k)], 1e-14 * n) << "n " << n << " rank " << rank;
  }
}

TEST(SymmetricEigen, Corners) {
  // Diagonal: returned as is, V = I.
  Eigen::Matrix3d D = Eigen::Vector3d(3.0, -1.0, 0.0).asDiagonal(), V;
  ASSERT_TRUE(symmetric_eigen(D, &V));
  EXPECT_EQ(D, Eigen::Matrix3d(Eigen::Vector3d(3.0, -1.0, 0.0).asDiagonal()));
  EXPECT_EQ(V, Eigen::Matrix3d::Identity());
  // Equal diagonal (τ = 0, a 45° rotation): eigenvalues a ± b.
  Eigen::Matrix2d E;
  E << 2.0, 0.5, 0.5, 2.0;
  ASSERT_TRUE(symmetric_eigen(E));
  EXPECT_NEAR(std::min(E(0, 0), E(1, 1)), 1.5, 1e-15);
  EXPECT_NEAR(std::max(E(0, 0), E(1, 1)), 2.5, 1e-15);
  // An off-diagonal far below eps·‖A‖: the diagonal stands as the eigenvalues.
  Eigen::Matrix2d H;
  H << 1e200, 1e-120, 1e-120, -1e200;
  ASSERT_TRUE(symmetric_eigen(H));
  EXPECT_DOUBLE_EQ(H(0, 0), 1e200);
  EXPECT_DOUBLE_EQ(H(1, 1), -1e200);
  EXPECT_LE(std::abs(H(0, 1)), 1e-300 * H(0, 0));
  // Zero and 1×1.
  Eigen::Matrix2d Z = Eigen::Matrix2d::Zero();
  EXPECT_TRUE(symmetric_eigen(Z));
  EXPECT_EQ(Z, Eigen::Matrix2d::Zero());
  Eigen::Matrix<double, 1, 1> one(-4.0);
  EXPECT_TRUE(symmetric_eigen(one));
  EXPECT_EQ(one(0, 0), -4.0);
  // Non-finite input: false, no hang.
  for (const double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    Eigen::Matrix3d B = Eigen::Matrix3d::Identity();
    B(0, 2) = B(2, 0) = bad;
    EXPECT_FALSE(symmetric_eigen(B));
  }
  // Entries whose squares over- or underflow: eigenvalues 2s and 0 all the same (work is scaled).
  for (const double s : {1e300, 1e-170}) {
    Eigen::Matrix2d M;
    M << s, s, s, s;
    ASSERT_TRUE(symmetric_eigen(M)) << s;
    EXPECT_NEAR(std::max(M(0, 0), M(1, 1)), 2.0 * s, 1e-15 * s) << s;
    EXPECT_LE(std::abs(std::min(M(0, 0), M(1, 1))), 1e-15 * s) << s;
  }
}

TEST(SymmetricEigen, IsCovarianceAgreesWithOpenCVsEigensolver) {
  // is_covariance() (Jacobi eigenvalues) against OpenCV's cv::eigen, an independent
  // implementation, on PSD matrices of every rank and on indefinite ones, away from the tolerance.
  std::mt19937_64 rng(4011);
  const auto oracle = [](const auto& C) {
    const double scale = C.cwiseAbs().maxCoeff();
    cv::Mat m, lam;
    cv::eigen2cv(C, m);
    cv::eigen(m, lam);
    double lo = 0.0;
    cv::minMaxLoc(lam, &lo);
    return lo / scale;
  };
  int accepted = 0, rejected = 0;
  for (int i = 0; i < 4000; ++i) {
    const double scale = test::log_uniform(rng, 1e-12, 1e6);
    Mat3 C3 = test::random_cov<3>(rng, i % 4, scale);
    Mat2 C2 = test::random_cov<2>(rng, i % 3, scale);
    if (i % 2) {  // minus a rank-one term: indefinite or not, the oracle says
      const Vec3 v = Vec3(test::uniform(rng, -1, 1), test::uniform(rng, -1, 1), test::uniform(rng, -1, 1)).normalized();
      C3 -= test::log_uniform(rng, 1e-6, 1.0) * scale * v * v.transpose();
      const Eigen::Vector2d w = Eigen::Vector2d(test::uniform(rng, -1, 1), test::uniform(rng, -1, 1)).normalized();
      C2 -= test::log_uniform(rng, 1e-6, 1.0) * scale * w * w.transpose();
    }
    if (i % 2 == 0) {  // PSD by construction, singular when the rank is below N
      ASSERT_TRUE(is_covariance(C3)) << C3;
      ASSERT_TRUE(is_covariance(C2)) << C2;
      accepted += 2;
      continue;
    }
    const double lo3 = oracle(C3), lo2 = oracle(C2);
    if (std::abs(lo3) > 1e-10) {  // otherwise too close to call
      ASSERT_EQ(is_covariance(C3), lo3 > 0) << C3 << "\nmin eigenvalue / scale " << lo3;
      (lo3 > 0 ? accepted : rejected)++;
    }
    if (std::abs(lo2) > 1e-10) {
      ASSERT_EQ(is_covariance(C2), lo2 > 0) << C2 << "\nmin eigenvalue / scale " << lo2;
      (lo2 > 0 ? accepted : rejected)++;
    }
  }
  EXPECT_GT(accepted, 1000);
  EXPECT_GT(rejected, 1000);
}

// Real photographs: OpenCV's calibrated chessboard views (Debian opencv-doc, left*.jpg and
// left_intrinsics.yml). The published per-view extrinsics give the camera attitude relative to
// the board and the true distance h to the board's plane; corners found by findChessboardCorners
// + cornerSubPix are the two image points, their known separation the length.
//
// Bound tested, per view and pair: |Δh| <= 3σ_h and |Δcentroid| <= 3σ_c, the first-order
// propagation of the view's published RMS reprojection error ε (px) taken as pixel noise of ε per
// coordinate (conservative by √2 for isotropic noise: a view's residuals are correlated, not
// independent), and of the published attitude's own fitting error, σ_θ = ε/ℓ_board rad per axis.
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>

#include "eigen_gtest.hpp"
#include "relalt/localization.hpp"

using namespace relalt;

namespace {

const std::string kData = RELALT_OPENCV_DATA_DIR;
const char* kViews[] = {"left01", "left02", "left03", "left04", "left05", "left06", "left07",
                        "left08", "left09", "left11", "left12", "left13", "left14"};

}  // namespace

TEST(RealImages, ChessboardViewsGiveTheDistanceToTheBoard) {
  cv::FileStorage fs(kData + "/left_intrinsics.yml", cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened()) << "install Debian's opencv-doc: " << kData << "/left_intrinsics.yml";
  cv::Mat A, dist, ext, errs;
  fs["camera_matrix"] >> A;
  fs["distortion_coefficients"] >> dist;
  fs["extrinsic_parameters"] >> ext;
  fs["per_view_reprojection_errors"] >> errs;
  const int bw = static_cast<int>(fs["board_width"]), bh = static_cast<int>(fs["board_height"]);
  const double sq = static_cast<double>(fs["square_size"]);
  ASSERT_EQ(ext.rows, 13);
  Intrinsics K{A.at<double>(0, 0), A.at<double>(1, 1), A.at<double>(0, 2), A.at<double>(1, 2), {}};
  for (int i = 0; i < 5; ++i) K.distortion[i] = dist.at<double>(i);

  int pairs = 0;
  double worst_ratio = 0;
  for (int v = 0; v < 13; ++v) {
    const cv::Mat img = cv::imread(kData + "/" + kViews[v] + ".jpg", cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(img.empty()) << kViews[v];
    std::vector<cv::Point2f> corners;
    ASSERT_TRUE(cv::findChessboardCorners(img, cv::Size(bw, bh), corners)) << kViews[v];
    cv::cornerSubPix(img, corners, cv::Size(11, 11), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 30, 0.01));
    const cv::Vec3d rvec(ext.at<double>(v, 0), ext.at<double>(v, 1), ext.at<double>(v, 2));
    const cv::Vec3d tvec(ext.at<double>(v, 3), ext.at<double>(v, 4), ext.at<double>(v, 5));
    cv::Matx33d Rm;
    cv::Rodrigues(rvec, Rm);
    Mat3 C_cv;  // board frame → camera
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) C_cv(r, c) = Rm(r, c);
    const Vec3 t(tvec[0], tvec[1], tvec[2]);
    const Vec3 p_c = -C_cv.transpose() * t;  // camera centre in board coordinates
    // The board's z axis: towards the board from the camera when p_c.z < 0.
    const Vec3 n = p_c.z() < 0 ? Vec3::UnitZ() : Vec3(-Vec3::UnitZ());
    const double h_true = std::abs(p_c.z());
    // The detector's corner order must be the one the extrinsics were fitted to.
    std::vector<cv::Point3d> obj;
    for (int i = 0; i < bh; ++i)
      for (int j = 0; j < bw; ++j) obj.emplace_back(j * sq, i * sq, 0.0);
    std::vector<cv::Point2d> proj;
    cv::projectPoints(obj, rvec, tvec, A, dist, proj);
    double rms = 0;
    for (std::size_t k = 0; k < obj.size(); ++k)
      rms += std::pow(proj[k].x - corners[k].x, 2) + std::pow(proj[k].y - corners[k].y, 2);
    rms = std::sqrt(rms / obj.size());
    const double eps = errs.at<float>(v);
    ASSERT_LT(rms, 3 * eps + 0.1) << kViews[v] << ": corner order differs from the calibration";

    // Pairs: both diagonals, and the two long edges.
    const int last = bw * bh - 1;
    const int pairs_idx[4][2] = {{0, last}, {bw - 1, last - (bw - 1)}, {0, bw - 1}, {last - (bw - 1), last}};
    for (const auto& pr : pairs_idx) {
      const Vec2 uv1(corners[pr[0]].x, corners[pr[0]].y), uv2(corners[pr[1]].x, corners[pr[1]].y);
      const Vec3 P(obj[pr[0]].x, obj[pr[0]].y, 0), Q(obj[pr[1]].x, obj[pr[1]].y, 0);
      const double l = (Q - P).norm();
      const Estimate e = estimate(uv1, uv2, K, C_cv, l, p_c, n);
      ASSERT_EQ(e.status, Status::ok) << kViews[v];
      const double l_px = (uv2 - uv1).norm();
      // First-order σ of h and of the centroid from pixel noise σ = ε per coordinate and from
      // the attitude's own fitting error σ_θ = ε/ℓ_board rad about each camera axis (ℓ_board the
      // board's diagonal in pixels); Jacobians by central differences of estimate().
      const double l_board = std::hypot(corners[0].x - corners[last].x, corners[0].y - corners[last].y);
      double var_h = 0, var_c = 0;
      auto accumulate = [&](const Estimate& ep, const Estimate& em, double step, double sigma) {
        var_h += std::pow((ep.altitude - em.altitude) / (2 * step) * sigma, 2);
        var_c += ((ep.centroid_ned - em.centroid_ned) / (2 * step) * sigma).squaredNorm();
      };
      for (int k = 0; k < 4; ++k) {
        const double step = 1e-3;
        Vec2 a1 = uv1, a2 = uv1, b1 = uv2, b2 = uv2;
        if (k < 2) { a1[k] += step; a2[k] -= step; } else { b1[k - 2] += step; b2[k - 2] -= step; }
        accumulate(estimate(a1, b1, K, C_cv, l, p_c, n), estimate(a2, b2, K, C_cv, l, p_c, n), step, eps);
      }
      for (int k = 0; k < 3; ++k) {
        const double step = 1e-6;
        const Mat3 Rp = Eigen::AngleAxisd(step, Vec3::Unit(k)).toRotationMatrix() * C_cv;
        const Mat3 Rn = Eigen::AngleAxisd(-step, Vec3::Unit(k)).toRotationMatrix() * C_cv;
        accumulate(estimate(uv1, uv2, K, Rp, l, p_c, n), estimate(uv1, uv2, K, Rn, l, p_c, n), step,
                   eps / l_board);
      }
      const double bound = 3 * std::sqrt(var_h) / h_true;
      const double bound_c = 3 * std::sqrt(var_c);
      const double rel = std::abs(e.altitude - h_true) / h_true;
      std::printf("[real] %s pair %2d-%2d: h_true %.4f m, h %.4f m, |dh|/h %.2e (3σ %.2e, eps %.3f px, "
                  "l_px %.0f), centroid error %.2f mm (3σ %.2f mm)\n",
                  kViews[v], pr[0], pr[1], h_true, e.altitude, rel, bound, eps, l_px,
                  1e3 * (e.centroid_ned - 0.5 * (P + Q)).norm(), 1e3 * bound_c);
      EXPECT_LE(rel, bound) << kViews[v];
      EXPECT_LE((e.centroid_ned - 0.5 * (P + Q)).norm(), bound_c) << kViews[v];
      worst_ratio = std::max(worst_ratio, rel / bound);
      ++pairs;
    }
  }
  EXPECT_EQ(pairs, 52);
  std::printf("[real] %d pairs, worst error / bound = %.2f\n", pairs, worst_ratio);
}

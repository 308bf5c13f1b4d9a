// relalt/symmetric_eigen.hpp — eigen-decomposition of a small real symmetric matrix by cyclic
// Jacobi rotations (Golub & Van Loan, Matrix Computations, 4th ed., §8.5.2–8.5.3).
//
// Model: A = V·diag(λ)·Vᵀ, V orthogonal, found as the product of plane rotations J(p, q, θ) that
// each zero A_pq; a sweep visits every p < q, convergence is quadratic (n = 2: one rotation;
// 3…28: 3–8 sweeps). Jacobi is backward stable and keeps small eigenvalues of a semi-definite
// matrix accurate relative to themselves (Demmel & Veselić 1992), which is what the covariance
// checks (uncertainty.hpp) and the pseudo-inverses (shape.cpp) need.
//
// Why not Eigen::SelfAdjointEigenSolver: every instantiation costs GCC ~10 s of compile time, and
// uncertainty.hpp is included by most of the library; this is ~40 lines, header-only, noexcept and
// allocation-free for fixed-size and fixed-max-size matrices. Eigenvalues come unsorted.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <limits>

namespace relalt {

/// Diagonalizes the symmetric matrix `A` in place (its diagonal becomes the eigenvalues, its
/// off-diagonal ~0) and, when `V` is not null, sets the columns of `*V` to the eigenvectors.
/// Reads only the full square `A` (both triangles, assumed equal). Returns false for a non-finite
/// `A` or when 64 sweeps do not converge (not seen for finite input).
template <typename MatA, typename MatV = MatA>
inline bool symmetric_eigen(MatA& A, MatV* V = nullptr) noexcept {
  const Eigen::Index n = A.rows();
  if (V != nullptr) V->setIdentity(n, n);
  if (n == 0) return true;  // maxCoeff() would read a coefficient that is not there
  const double scale = A.cwiseAbs().maxCoeff();  // work on A/scale: no over- or underflow
  if (!std::isfinite(scale)) return false;
  if (scale == 0.0) return true;
  A /= scale;
  const double fro2 = A.squaredNorm();
  const double eps = std::numeric_limits<double>::epsilon();
  // Raw storage (Eigen's coeffRef is a call per entry in unoptimized and sanitized builds, where
  // it made this loop ~100× slower). A is symmetric, so a[i + j·lda] is A(i, j) in either
  // storage order; V's order matters: (i, j) is v[i·vi + j·vj].
  double* const a = A.data();
  const Eigen::Index lda = A.outerStride();
  double* const v = V != nullptr ? V->data() : nullptr;
  const Eigen::Index vi = V == nullptr ? 0 : (MatV::IsRowMajor ? V->outerStride() : 1);
  const Eigen::Index vj = V == nullptr ? 0 : (MatV::IsRowMajor ? 1 : V->outerStride());
  bool converged = false;
  for (int sweep = 0; sweep < 64 && !converged; ++sweep) {
    double off = 0.0;
    for (Eigen::Index q = 1; q < n; ++q)
      for (Eigen::Index p = 0; p < q; ++p) off += a[p + q * lda] * a[p + q * lda];
    converged = off <= eps * eps * fro2;  // every |A_pq| below eps·‖A‖_F
    if (converged) break;
    // The first sweeps rotate only the larger entries (the threshold of Numerical Recipes'
    // jacobi, §11.1): the same result with fewer rotations.
    const double skip = sweep < 3 ? 0.2 * std::sqrt(off) / static_cast<double>(n * n) : 0.0;
    for (Eigen::Index p = 0; p < n; ++p) {
      for (Eigen::Index q = p + 1; q < n; ++q) {
        double* const cp = a + p * lda;  // column p (= row p)
        double* const cq = a + q * lda;
        const double apq = cq[p];
        if (std::abs(apq) <= skip) continue;
        const double app = cp[p], aqq = cq[q];
        // Negligible next to both diagonal entries (late sweeps): zero it, no rotation.
        const double g = 100.0 * std::abs(apq);
        if (sweep > 3 && std::abs(app) + g == std::abs(app) && std::abs(aqq) + g == std::abs(aqq)) {
          cq[p] = cp[q] = 0.0;
          continue;
        }
        // The smaller root t = tan θ of t² + 2τt − 1 = 0 (|θ| ≤ π/4: the stable choice).
        const double tau = (aqq - app) / (2.0 * apq);
        const double t = std::abs(tau) > 1e150 ? 0.5 / tau
                                               : std::copysign(1.0, tau) / (std::abs(tau) + std::sqrt(1.0 + tau * tau));
        const double c = 1.0 / std::sqrt(1.0 + t * t);
        const double s = t * c;
        // A ← Jᵀ·A·J on rows and columns p, q, kept symmetric by hand (half the work).
        cp[p] = app - t * apq;
        cq[q] = aqq + t * apq;
        cq[p] = cp[q] = 0.0;
        for (Eigen::Index k = 0; k < n; ++k) {
          if (k == p || k == q) continue;
          const double akp = cp[k], akq = cq[k];
          cp[k] = a[p + k * lda] = c * akp - s * akq;
          cq[k] = a[q + k * lda] = s * akp + c * akq;
        }
        if (v != nullptr) {
          for (Eigen::Index k = 0; k < n; ++k) {  // V ← V·J
            double& vkp = v[k * vi + p * vj];
            double& vkq = v[k * vi + q * vj];
            const double x = vkp, y = vkq;
            vkp = c * x - s * y;
            vkq = s * x + c * y;
          }
        }
      }
    }
  }
  A *= scale;
  return converged;
}

}  // namespace relalt

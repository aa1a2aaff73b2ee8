// SPDX-License-Identifier: GPL-3.0-or-later
// Direct least-squares ellipse fit (Fitzgibbon, Pilu, Fisher 1999; thesis Eq. 57–58) in the
// numerically stable block form of Halíř and Flusser (1998), on points normalised to their
// centroid and RMS radius sqrt(2) (Hartley-style), so that the scatter matrices are well
// conditioned whatever the pixel coordinates are.

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "engine/detection/stereo_detection.h"

namespace waymark::detection {
namespace {

// Centre, semi-axes and angle of the conic a x^2 + b xy + c y^2 + d x + e y + f = 0; false when it
// is not a real ellipse.
bool ConicGeometry(Conic& conic) {
  const double a = conic.a, b = conic.b, c = conic.c, d = conic.d, e = conic.e, f = conic.f;
  const double det = 4.0 * a * c - b * b;
  if (!(det > 0.0)) return false;
  // The centre is where the gradient vanishes: [2a b; b 2c] x = -[d; e].
  const Eigen::Vector2d centre((b * e - 2.0 * c * d) / det, (b * d - 2.0 * a * e) / det);
  // At the centre the conic is u^T A u + f0 = 0.
  const double f0 = f + 0.5 * (d * centre.x() + e * centre.y());
  Eigen::Matrix2d A;
  A << a, 0.5 * b, 0.5 * b, c;
  if (a < 0.0) A = -A;  // 4ac - b^2 > 0: a and c share their sign; make A positive definite
  const double g = a < 0.0 ? f0 : -f0;  // u^T A u = g
  if (!(g > 0.0)) return false;         // imaginary ellipse
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(A);
  const Eigen::Vector2d lambda = eig.eigenvalues();  // ascending
  if (!(lambda(0) > 0.0)) return false;
  conic.centre = centre;
  conic.semi_major = std::sqrt(g / lambda(0));
  conic.semi_minor = std::sqrt(g / lambda(1));
  const Eigen::Vector2d major = eig.eigenvectors().col(0);
  double angle = std::atan2(major.y(), major.x());
  if (angle > std::numbers::pi / 2) angle -= std::numbers::pi;
  if (angle <= -std::numbers::pi / 2) angle += std::numbers::pi;
  conic.angle_rad = angle;
  return std::isfinite(conic.semi_major) && std::isfinite(conic.semi_minor);
}

}  // namespace

std::optional<Conic> FitEllipseDirect(const std::vector<Eigen::Vector2d>& points) {
  const int n = static_cast<int>(points.size());
  if (n < 6) return std::nullopt;
  for (const auto& p : points) {
    if (!p.allFinite()) return std::nullopt;
  }
  // Normalise: centroid at 0, RMS distance sqrt(2).
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : points) mean += p;
  mean /= n;
  double spread = 0.0;
  for (const auto& p : points) spread += (p - mean).squaredNorm();
  spread = std::sqrt(spread / n);
  if (!(spread > 0.0)) return std::nullopt;
  const double s = std::sqrt(2.0) / spread;

  // Halíř–Flusser: D1 = [x^2, xy, y^2], D2 = [x, y, 1].
  Eigen::MatrixXd d1(n, 3), d2(n, 3);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d q = s * (points[i] - mean);
    d1.row(i) << q.x() * q.x(), q.x() * q.y(), q.y() * q.y();
    d2.row(i) << q.x(), q.y(), 1.0;
  }
  const Eigen::Matrix3d s1 = d1.transpose() * d1;
  const Eigen::Matrix3d s2 = d1.transpose() * d2;
  const Eigen::Matrix3d s3 = d2.transpose() * d2;
  // Collinear points make S3 (the scatter of [x, y, 1]) singular: no conic is determined.
  const Eigen::JacobiSVD<Eigen::Matrix3d> s3_svd(s3);
  const Eigen::Vector3d sv = s3_svd.singularValues();
  if (!(sv(2) > 1e-10 * sv(0))) return std::nullopt;
  const Eigen::Matrix3d t = -s3.ldlt().solve(s2.transpose());
  const Eigen::Matrix3d m = s1 + s2 * t;
  // Premultiply by the inverse of the constraint matrix C1 = [0 0 2; 0 -1 0; 2 0 0] (Eq. 58).
  Eigen::Matrix3d reduced;
  reduced.row(0) = m.row(2) / 2.0;
  reduced.row(1) = -m.row(1);
  reduced.row(2) = m.row(0) / 2.0;
  const Eigen::EigenSolver<Eigen::Matrix3d> eig(reduced);
  // The ellipse is the eigenvector with 4ac - b^2 > 0 (exactly one for a non-degenerate set; on
  // noise-free points the smallest |eigenvalue| decides between near-ties).
  int best = -1;
  double best_eigenvalue = 0.0;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(eig.eigenvalues()(k).imag()) > 1e-9 * (1.0 + std::abs(eig.eigenvalues()(k))))
      continue;
    const Eigen::Vector3d v = eig.eigenvectors().col(k).real();
    const double constraint = 4.0 * v(0) * v(2) - v(1) * v(1);
    if (!(constraint > 0.0)) continue;
    const double lambda = eig.eigenvalues()(k).real();
    if (best < 0 || std::abs(lambda) < std::abs(best_eigenvalue)) {
      best = k;
      best_eigenvalue = lambda;
    }
  }
  if (best < 0) return std::nullopt;
  const Eigen::Vector3d a1 = eig.eigenvectors().col(best).real();
  const Eigen::Vector3d a2 = t * a1;

  // Back to the input coordinates: q = H p with H = [s 0 -s mx; 0 s -s my; 0 0 1], Q = H^T Q' H.
  Eigen::Matrix3d qn;
  qn << a1(0), a1(1) / 2, a2(0) / 2, a1(1) / 2, a1(2), a2(1) / 2, a2(0) / 2, a2(1) / 2, a2(2);
  Eigen::Matrix3d h;
  h << s, 0, -s * mean.x(), 0, s, -s * mean.y(), 0, 0, 1;
  const Eigen::Matrix3d q = h.transpose() * qn * h;
  Conic conic;
  conic.a = q(0, 0);
  conic.b = 2 * q(0, 1);
  conic.c = q(1, 1);
  conic.d = 2 * q(0, 2);
  conic.e = 2 * q(1, 2);
  conic.f = q(2, 2);
  const double constraint = 4 * conic.a * conic.c - conic.b * conic.b;
  if (!(constraint > 0.0) || !std::isfinite(constraint)) return std::nullopt;
  const double scale = 1.0 / std::sqrt(constraint);  // Eq. 58 in the input coordinates
  for (double* coefficient : {&conic.a, &conic.b, &conic.c, &conic.d, &conic.e, &conic.f})
    *coefficient *= scale;
  if (!ConicGeometry(conic)) return std::nullopt;
  return conic;
}

}  // namespace waymark::detection

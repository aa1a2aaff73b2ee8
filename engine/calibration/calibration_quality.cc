// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/calibration/calibration_quality.h"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/geometry/rotation.h"

namespace waymark::calibration {
namespace {

// Grid point (i, j) of a columns x rows grid spanning the image corners to corners.
Eigen::Vector2d GridPixel(const CameraModel& cam, int i, int j, int columns, int rows) {
  return {(cam.width() - 1.0) * i / (columns - 1), (cam.height() - 1.0) * j / (rows - 1)};
}

// d(pixel)/d(parameters) at a fixed camera-frame point, by central differences (the templated
// projection is cheap; 10 parameters).
Eigen::Matrix<double, 2, 10> ParameterJacobian(const CameraModel& cam, const Eigen::Vector3d& p) {
  const std::vector<double> params = cam.Parameters();
  Eigen::Matrix<double, 2, 10> j;
  for (int k = 0; k < 10; ++k) {
    const double h = std::max(1e-7, 1e-7 * std::abs(params[k]));
    std::vector<double> plus = params;
    std::vector<double> minus = params;
    plus[k] += h;
    minus[k] -= h;
    double qp[2];
    double qm[2];
    CameraModel::ProjectWithParameters(plus.data(), p.data(), qp);
    CameraModel::ProjectWithParameters(minus.data(), p.data(), qm);
    j(0, k) = (qp[0] - qm[0]) / (2.0 * h);
    j(1, k) = (qp[1] - qm[1]) / (2.0 * h);
  }
  return j;
}

Eigen::Matrix3d SkewSymmetric(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

}  // namespace

UncertaintyMap ProjectionUncertainty(const MonoCalibrationResult& calibration,
                                     double working_distance_m, int columns, int rows) {
  Require(calibration.IsUsable(), "projection uncertainty of an unusable calibration");
  Require(!calibration.parameter_std.empty(),
          "projection uncertainty needs the calibration covariance (compute_covariance)");
  Require(working_distance_m > 0.0, "working distance must be positive");
  Require(columns >= 2 && rows >= 2, "uncertainty grid needs at least 2 x 2 points");
  const CameraModel& cam = calibration.camera;
  UncertaintyMap map;
  map.columns = columns;
  map.rows = rows;
  map.working_distance_m = working_distance_m;
  std::vector<int> grid_index;  // grid point of each valid row block
  std::vector<Eigen::Vector3d> points;
  for (int j = 0; j < rows; ++j) {
    for (int i = 0; i < columns; ++i) {
      const auto ray = cam.Unproject(GridPixel(cam, i, j, columns, rows));
      if (!ray) continue;
      points.push_back(*ray * (working_distance_m / ray->z()));
      grid_index.push_back(j * columns + i);
    }
  }
  const int n = static_cast<int>(points.size());
  Eigen::MatrixXd j_theta(2 * n, 10);  // pixel shifts per intrinsic parameter
  Eigen::MatrixXd j_rigid(2 * n, 6);   // pixel shifts per rigid motion of the camera frame
  for (int k = 0; k < n; ++k) {
    j_theta.middleRows<2>(2 * k) = ParameterJacobian(cam, points[k]);
    const Eigen::Matrix<double, 2, 3> dq_dp = cam.ProjectionJacobian(points[k]);
    Eigen::Matrix<double, 3, 6> dp_dt;
    dp_dt.leftCols<3>() = -SkewSymmetric(points[k]);  // d(R p)/d(rotation vector) at identity
    dp_dt.rightCols<3>() = Eigen::Matrix3d::Identity();
    j_rigid.middleRows<2>(2 * k) = dq_dp * dp_dt;
  }
  // Projector onto the shifts a rigid frame change cannot produce.
  const Eigen::MatrixXd rigid_pinv = j_rigid.completeOrthogonalDecomposition().pseudoInverse();
  const Eigen::MatrixXd aligned_j = j_theta - j_rigid * (rigid_pinv * j_theta);
  const Eigen::MatrixXd sigma_aligned = aligned_j * calibration.covariance * aligned_j.transpose();
  const Eigen::MatrixXd sigma_raw = j_theta * calibration.covariance * j_theta.transpose();
  map.std_px.assign(static_cast<std::size_t>(columns) * rows,
                    std::numeric_limits<double>::quiet_NaN());
  double sum = 0.0;
  double sum_raw = 0.0;
  for (int k = 0; k < n; ++k) {
    const double aligned =
        std::sqrt(std::max(0.0, sigma_aligned.block<2, 2>(2 * k, 2 * k).trace() / 2.0));
    const double raw = std::sqrt(std::max(0.0, sigma_raw.block<2, 2>(2 * k, 2 * k).trace() / 2.0));
    map.std_px[grid_index[k]] = aligned;
    sum += aligned;
    sum_raw += raw;
    map.max_std_px = std::max(map.max_std_px, aligned);
    map.max_unaligned_std_px = std::max(map.max_unaligned_std_px, raw);
  }
  map.mean_std_px = n > 0 ? sum / n : 0.0;
  map.mean_unaligned_std_px = n > 0 ? sum_raw / n : 0.0;
  const double mm_per_px = MmFromM(working_distance_m) / cam.intrinsics().fx;
  map.mean_lateral_std_mm = map.mean_std_px * mm_per_px;
  map.max_lateral_std_mm = map.max_std_px * mm_per_px;
  return map;
}

CrossValidation CrossValidate(int width, int height,
                              const std::vector<Eigen::Vector3d>& plate_points,
                              const std::vector<PlateObservation>& views, double working_distance_m,
                              const CalibrationOptions& options) {
  CrossValidation cv_result;
  std::vector<PlateObservation> first;
  std::vector<PlateObservation> second;
  for (std::size_t v = 0; v < views.size(); ++v) (v % 2 == 0 ? first : second).push_back(views[v]);
  CalibrationOptions half_options = options;
  half_options.compute_covariance = false;
  const MonoCalibrationResult a = CalibrateMono(width, height, plate_points, first, half_options);
  const MonoCalibrationResult b = CalibrateMono(width, height, plate_points, second, half_options);
  if (!a.IsUsable() || !b.IsUsable()) {
    cv_result.message = "cross-validation needs each half of the views to calibrate on its own: " +
                        (a.IsUsable() ? b.message : a.message);
    return cv_result;
  }
  cv_result.rms_first_px = a.rms_px;
  cv_result.rms_second_px = b.rms_px;
  constexpr int kColumns = 16;
  constexpr int kRows = 13;
  std::vector<Eigen::Vector3d> points_a;  // grid unprojected with half A at the working distance
  std::vector<Eigen::Vector2d> pixels;
  for (int j = 0; j < kRows; ++j) {
    for (int i = 0; i < kColumns; ++i) {
      const Eigen::Vector2d pixel = GridPixel(a.camera, i, j, kColumns, kRows);
      const auto ray = a.camera.Unproject(pixel);
      if (!ray) continue;
      points_a.push_back(*ray * (working_distance_m / ray->z()));
      pixels.push_back(pixel);
    }
  }
  auto differences = [&](const Pose& b_from_a, double& mean, double& max) {
    double sum = 0.0;
    int count = 0;
    max = 0.0;
    for (std::size_t k = 0; k < points_a.size(); ++k) {
      const auto q = b.camera.Project(b_from_a * points_a[k]);
      if (!q) continue;
      const double d = (*q - pixels[k]).norm();
      sum += d;
      max = std::max(max, d);
      ++count;
    }
    mean = count > 0 ? sum / count : 0.0;
    return count;
  };
  const int count = differences(Pose(), cv_result.mean_unaligned_difference_px,
                                cv_result.max_unaligned_difference_px);
  // Gauss-Newton over a small rigid transform [rotation vector, translation] minimising the
  // reprojection differences of the grid (numeric Jacobian: 6 parameters, ~200 points).
  Eigen::Matrix<double, 6, 1> x = Eigen::Matrix<double, 6, 1>::Zero();
  auto to_pose = [](const Eigen::Matrix<double, 6, 1>& v) {
    return Pose::FromTranslationRotationVector(v.tail<3>(), v.head<3>());
  };
  auto residuals = [&](const Eigen::Matrix<double, 6, 1>& v) {
    Eigen::VectorXd r = Eigen::VectorXd::Zero(2 * static_cast<int>(points_a.size()));
    const Pose t = to_pose(v);
    for (std::size_t k = 0; k < points_a.size(); ++k) {
      const auto q = b.camera.Project(t * points_a[k]);
      if (q) r.segment<2>(2 * static_cast<int>(k)) = *q - pixels[k];
    }
    return r;
  };
  for (int iteration = 0; iteration < 10; ++iteration) {
    const Eigen::VectorXd r0 = residuals(x);
    Eigen::MatrixXd j(r0.size(), 6);
    for (int p = 0; p < 6; ++p) {
      Eigen::Matrix<double, 6, 1> step = x;
      const double h = p < 3 ? 1e-7 : 1e-7 * working_distance_m;
      step[p] += h;
      j.col(p) = (residuals(step) - r0) / h;
    }
    const Eigen::Matrix<double, 6, 1> delta = (j.transpose() * j).ldlt().solve(-j.transpose() * r0);
    if (!delta.allFinite()) break;
    x += delta;
    if (delta.norm() < 1e-12) break;
  }
  differences(to_pose(x), cv_result.mean_difference_px, cv_result.max_difference_px);
  cv_result.ok = count > 0;
  std::ostringstream message;
  message.precision(3);
  message << "two halves of " << views.size() << " views disagree by "
          << cv_result.mean_difference_px << " px on average, " << cv_result.max_difference_px
          << " px at worst (after aligning "
          << "their camera frames; " << cv_result.mean_unaligned_difference_px << " px without)";
  cv_result.message = message.str();
  return cv_result;
}

CoverageReport AssessCoverage(const CameraModel& camera,
                              const std::vector<Eigen::Vector3d>& plate_points,
                              const std::vector<PlateObservation>& views) {
  CoverageReport report;
  constexpr int kColumns = 6;
  constexpr int kRows = 5;
  std::vector<int> hits(kColumns * kRows, 0);
  double tilt_x_min = 1e9, tilt_x_max = -1e9, tilt_y_min = 1e9, tilt_y_max = -1e9;
  int posed = 0;
  cv::Mat k;
  cv::eigen2cv(camera.K(), k);
  for (const PlateObservation& obs : views) {
    std::vector<cv::Point3d> obj;
    std::vector<cv::Point2d> img;
    for (std::size_t i = 0; i < obs.point_ids.size(); ++i) {
      const Eigen::Vector2d& px = obs.pixels[i];
      const int cx =
          std::clamp(static_cast<int>(px.x() / camera.width() * kColumns), 0, kColumns - 1);
      const int cy = std::clamp(static_cast<int>(px.y() / camera.height() * kRows), 0, kRows - 1);
      ++hits[cy * kColumns + cx];
      const auto n = camera.UndistortPixel(px);
      if (!n) continue;
      const Eigen::Vector3d& p = plate_points.at(obs.point_ids[i]);
      obj.emplace_back(p.x(), p.y(), p.z());
      img.emplace_back(n->x(), n->y());
    }
    if (obj.size() < 4) continue;
    cv::Mat rvec, tvec;
    if (!cv::solvePnP(obj, img, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvec, tvec, false,
                      cv::SOLVEPNP_IPPE)) {
      continue;
    }
    cv::Mat rmat;
    cv::Rodrigues(rvec, rmat);
    Eigen::Matrix3d r;
    cv::cv2eigen(rmat, r);
    // Tilt of the plate normal about the camera's X and Y axes.
    const Eigen::Vector3d normal = r.col(2) * (r(2, 2) < 0.0 ? -1.0 : 1.0);
    const double tilt_x = DegFromRad(std::atan2(normal.y(), normal.z()));
    const double tilt_y = DegFromRad(std::atan2(normal.x(), normal.z()));
    tilt_x_min = std::min(tilt_x_min, tilt_x);
    tilt_x_max = std::max(tilt_x_max, tilt_x);
    tilt_y_min = std::min(tilt_y_min, tilt_y);
    tilt_y_max = std::max(tilt_y_max, tilt_y);
    ++posed;
  }
  const int covered =
      static_cast<int>(std::count_if(hits.begin(), hits.end(), [](int h) { return h > 0; }));
  report.area_fraction = static_cast<double>(covered) / hits.size();
  if (posed > 0) {
    report.tilt_x_range_deg = tilt_x_max - tilt_x_min;
    report.tilt_y_range_deg = tilt_y_max - tilt_y_min;
  }
  // 40° of tilt range per axis (±20°) is what makes focal length and distortion separable.
  constexpr double kGoodTiltRangeDeg = 40.0;
  const double tilt_score = 0.5 * (std::min(1.0, report.tilt_x_range_deg / kGoodTiltRangeDeg) +
                                   std::min(1.0, report.tilt_y_range_deg / kGoodTiltRangeDeg));
  const double count_score = std::min(1.0, views.size() / 20.0);
  report.score = 0.45 * report.area_fraction + 0.4 * tilt_score + 0.15 * count_score;

  // Advice: empty regions first (named by position), then tilts, then count.
  auto region_name = [&](int cx, int cy) {
    const char* vertical = cy < kRows / 2 ? "top" : (cy > kRows / 2 ? "bottom" : "middle");
    const char* horizontal =
        cx < kColumns / 3 ? "left" : (cx >= 2 * kColumns / 3 ? "right" : "centre");
    std::string name = std::string(vertical) + "-" + horizontal;
    if (name == "middle-centre") name = "centre";
    return name;
  };
  std::vector<std::string> empty_regions;
  for (int cy = 0; cy < kRows; ++cy) {
    for (int cx = 0; cx < kColumns; ++cx) {
      if (hits[cy * kColumns + cx] > 0) continue;
      const std::string name = region_name(cx, cy);
      if (std::find(empty_regions.begin(), empty_regions.end(), name) == empty_regions.end()) {
        empty_regions.push_back(name);
      }
    }
  }
  for (const std::string& region : empty_regions) {
    report.advice.push_back("Place the plate near the " + region +
                            (region == "centre" ? " of the image." : " corner of the image."));
  }
  if (report.tilt_x_range_deg < kGoodTiltRangeDeg) {
    report.advice.push_back(
        "Tilt the plate about its X axis (top edge towards and away from the "
        "camera) by 20-35 degrees.");
  }
  if (report.tilt_y_range_deg < kGoodTiltRangeDeg) {
    report.advice.push_back(
        "Tilt the plate about its Y axis (left edge towards and away from the "
        "camera) by 20-35 degrees.");
  }
  if (views.size() < 20) {
    report.advice.push_back("Capture " + std::to_string(20 - views.size()) +
                            " more views (20 or more give a stable calibration).");
  }
  return report;
}

}  // namespace waymark::calibration

// SPDX-License-Identifier: GPL-3.0-or-later
// Stereo calibration: our pipeline (DetectCirclePlate + CalibrateStereo with perspective
// correction) against OpenCV's (findCirclesGrid + calibrateCamera + stereoCalibrate), on the same
// simulated views (those of `waymark-cli experiment stereo-accuracy`), both scored against the
// ground truth and timed in the same run. A timing program rather than a Google Benchmark: one
// calibration is the unit of work and its accuracy matters as much as its time.
//
//   stereo_calibration_bench [--width 2560 --height 2048] [--views 60] [--seed 1]
//
// The ctest smoke run uses 1280 x 1024 and 8 views; run the binary by hand for the full-size
// figures. Exit status 1 when either pipeline fails to calibrate.
//
// Fairness notes. Both pipelines get the same images and use the 5-coefficient Brown–Conrady
// model. OpenCV's symmetric 7 x 7 grid is ambiguous under 90° turns, so its points are given their
// plate ids by the nearest TRUE projected mark (a discrete labelling done by the harness, outside
// the timed region; it does not move any coordinate). OpenCV's blob detector is tuned for this
// plate (circularity filter so the orientation triangle is not taken for a mark, area limits from
// the image size). stereoCalibrate refines both cameras' intrinsics jointly with the extrinsics
// (CALIB_USE_INTRINSIC_GUESS), as our joint solve does. Ceres runs with 2 threads; OpenCV uses its
// default thread pool.

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>
#include <string>

#include "engine/core/units.h"
#include "engine/sim/simulated_camera_pair.h"
#include "tests/experiments/stereo_accuracy_experiment.h"

namespace {
using namespace waymark::calibration;  // the calibration vocabulary, used throughout

using namespace waymark;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

struct Score {
  bool ok = false;
  std::string message;
  int views = 0;
  double fx[2] = {0, 0};  // |error| px, left / right
  double fy[2] = {0, 0};
  double cx[2] = {0, 0};
  double cy[2] = {0, 0};
  double distortion_rms[2] = {0, 0};  // px
  double t_mm = 0.0;
  double r_deg = 0.0;
  double detect_s = 0.0;
  double calibrate_s = 0.0;
};

void ScoreRig(const StereoRig& rig, const sim::Scenario& s, Score& score) {
  for (int c = 0; c < 2; ++c) {
    const CameraModel truth = c == 0 ? s.rig.left.Model() : s.rig.right.Model();
    const CameraModel& est = c == 0 ? rig.left() : rig.right();
    score.fx[c] = std::abs(est.intrinsics().fx - truth.intrinsics().fx);
    score.fy[c] = std::abs(est.intrinsics().fy - truth.intrinsics().fy);
    score.cx[c] = std::abs(est.intrinsics().cx - truth.intrinsics().cx);
    score.cy[c] = std::abs(est.intrinsics().cy - truth.intrinsics().cy);
    double max = 0.0;
    experiments::DistortionEffect(truth, est, score.distortion_rms[c], max);
  }
  const PoseDifference d =
      Difference(rig.right_from_left().WithFrames({}, {}), s.right_from_left().WithFrames({}, {}));
  score.t_mm = MmFromM(d.translation_m);
  score.r_deg = DegFromRad(d.rotation_rad);
}

cv::Ptr<cv::FeatureDetector> BlobDetector(int width) {
  cv::SimpleBlobDetector::Params p;
  const double scale = width / 2560.0;
  p.filterByColor = true;
  p.blobColor = 0;
  p.filterByArea = true;
  p.minArea = static_cast<float>(150.0 * scale * scale);  // marks are ~900 px² at 2560 wide
  p.maxArea = static_cast<float>(4000.0 * scale * scale);
  p.filterByCircularity = true;
  p.minCircularity = 0.8f;  // the orientation triangle is ~0.6
  p.filterByConvexity = true;
  p.minConvexity = 0.9f;
  p.filterByInertia = true;
  p.minInertiaRatio = 0.3f;  // ellipses of plates tilted up to ~70°
  return cv::SimpleBlobDetector::create(p);
}

// OpenCV's centres relabelled to plate ids by the nearest true projection (harness only).
bool OpenCvDetect(const Image8& image, const CameraModel& truth, const Pose& camera_from_plate,
                  const std::vector<Eigen::Vector3d>& marks,
                  const cv::Ptr<cv::FeatureDetector>& blobs, std::vector<cv::Point2f>& ordered,
                  double& seconds) {
  const cv::Mat mat(image.height, image.width, CV_8UC1,
                    const_cast<std::uint8_t*>(image.pixels.data()));
  std::vector<cv::Point2f> centres;
  const auto start = Clock::now();
  const bool found =
      cv::findCirclesGrid(mat, cv::Size(7, 7), centres, cv::CALIB_CB_SYMMETRIC_GRID, blobs);
  seconds += Seconds(start);
  if (!found || centres.size() != marks.size()) return false;
  ordered.assign(marks.size(), cv::Point2f(0, 0));
  std::vector<bool> taken(marks.size(), false);
  for (const cv::Point2f& c : centres) {
    int best = -1;
    double best_d = 1e18;
    for (std::size_t id = 0; id < marks.size(); ++id) {
      const auto p = truth.Project(camera_from_plate * marks[id]);
      if (!p) continue;
      const double d = (Eigen::Vector2d(c.x, c.y) - *p).squaredNorm();
      if (d < best_d) {
        best_d = d;
        best = static_cast<int>(id);
      }
    }
    if (best < 0 || taken[best]) return false;
    taken[best] = true;
    ordered[best] = c;
  }
  return true;
}

StereoRig RigFromOpenCv(const cv::Mat& k1, const cv::Mat& d1, const cv::Mat& k2, const cv::Mat& d2,
                        const cv::Mat& r, const cv::Mat& t, int width, int height) {
  auto camera = [&](const cv::Mat& k, const cv::Mat& d) {
    return CameraModel(width, height,
                       Intrinsics{k.at<double>(0, 0), k.at<double>(1, 1), k.at<double>(0, 2),
                                  k.at<double>(1, 2), 0.0},
                       // OpenCV's order: k1 k2 p1 p2 k3.
                       Distortion{d.at<double>(0), d.at<double>(1), d.at<double>(4),
                                  d.at<double>(2), d.at<double>(3)});
  };
  Eigen::Matrix3d rotation;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) rotation(i, j) = r.at<double>(i, j);
  }
  const Eigen::Vector3d translation(t.at<double>(0), t.at<double>(1), t.at<double>(2));
  return StereoRig(camera(k1, d1), camera(k2, d2), Pose(rotation, translation));
}

int Run(int width, int height, int views, std::uint64_t seed) {
  experiments::StereoAccuracyOptions options;
  options.views = views;
  options.seed = seed;
  options.scenario.seed = seed;
  if (width != options.scenario.rig.left.width_px)
    sim::SetResolution(options.scenario, width, height);
  const experiments::PlateScene scene = experiments::MakePlateScene(options.scenario);
  const sim::Scenario& s = scene.scenario;
  const std::vector<Pose> placements = experiments::CalibrationPlacements(options);
  const std::vector<Eigen::Vector3d> marks = scene.plate.MarkCentres();
  const CameraModel true_left = s.rig.left.Model();
  const CameraModel true_right = s.rig.right.Model();
  const Pose right_from_left = s.right_from_left().WithFrames({}, {});

  Pose world_from_left = Pose::Identity();
  sim::SimulatedCameraPair cameras(s, [&world_from_left] { return world_from_left; });
  cameras.Open();
  const auto blobs = BlobDetector(width);

  Score ours;
  Score cv_score;
  std::vector<PlateDetection> our_left, our_right;
  std::vector<std::vector<cv::Point3f>> cv_object;
  std::vector<std::vector<cv::Point2f>> cv_left, cv_right;
  std::vector<cv::Point3f> object;
  for (const auto& m : marks)
    object.emplace_back(static_cast<float>(m.x()), static_cast<float>(m.y()), 0.0f);
  double render_s = 0.0;
  for (const Pose& left_from_plate : placements) {
    world_from_left = experiments::WorldFromPlate() * left_from_plate.inverse();
    auto start = Clock::now();
    const FramePair pair = cameras.Grab();
    render_s += Seconds(start);
    start = Clock::now();
    PlateDetection l = DetectCirclePlate(pair.left, scene.plate);
    PlateDetection r = DetectCirclePlate(pair.right, scene.plate);
    ours.detect_s += Seconds(start);
    if (l.found && r.found) {
      our_left.push_back(std::move(l));
      our_right.push_back(std::move(r));
    }
    std::vector<cv::Point2f> a, b;
    const bool fa =
        OpenCvDetect(pair.left, true_left, left_from_plate, marks, blobs, a, cv_score.detect_s);
    const bool fb = OpenCvDetect(pair.right, true_right, right_from_left * left_from_plate, marks,
                                 blobs, b, cv_score.detect_s);
    if (fa && fb) {
      cv_object.push_back(object);
      cv_left.push_back(std::move(a));
      cv_right.push_back(std::move(b));
    }
  }
  ours.views = static_cast<int>(our_left.size());
  cv_score.views = static_cast<int>(cv_left.size());

  auto start = Clock::now();
  const StereoCalibrationResult calib = experiments::CalibrateWithPerspectiveCorrection(
      width, height, scene.plate, our_left, our_right, options.perspective_iterations);
  ours.calibrate_s = Seconds(start);
  ours.ok = calib.IsUsable();
  ours.message = calib.message;
  if (ours.ok) ScoreRig(*calib.rig, s, ours);

  if (cv_score.views >= 4) {
    start = Clock::now();
    const cv::Size size(width, height);
    cv::Mat k1, d1, k2, d2, r, t, e, f;
    std::vector<cv::Mat> rv, tv;
    const double rms1 = cv::calibrateCamera(cv_object, cv_left, size, k1, d1, rv, tv);
    const double rms2 = cv::calibrateCamera(cv_object, cv_right, size, k2, d2, rv, tv);
    const double rms = cv::stereoCalibrate(
        cv_object, cv_left, cv_right, k1, d1, k2, d2, size, r, t, e, f,
        cv::CALIB_USE_INTRINSIC_GUESS,
        cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-9));
    cv_score.calibrate_s = Seconds(start);
    cv_score.ok = std::isfinite(rms);
    char text[160];
    std::snprintf(text, sizeof(text), "rms left %.4f px, right %.4f px, stereo %.4f px", rms1, rms2,
                  rms);
    cv_score.message = text;
    if (cv_score.ok) ScoreRig(RigFromOpenCv(k1, d1, k2, d2, r, t, width, height), s, cv_score);
  } else {
    cv_score.message = "findCirclesGrid found the plate in both images of only " +
                       std::to_string(cv_score.views) + " views";
  }

  std::printf("## stereo calibration benchmark, %dx%d, %d views (seed %llu), render %.1f s\n\n",
              width, height, views, static_cast<unsigned long long>(seed), render_s);
  std::printf("ours:   %s\nopencv: %s\n\n", ours.message.c_str(), cv_score.message.c_str());
  std::printf(
      "| |error| vs truth | ours | OpenCV | ours at least as accurate |\n|---|---|---|---|\n");
  int worse = 0;
  auto line = [&](const char* name, double a, double b) {
    const bool better = a <= b;
    worse += better ? 0 : 1;
    std::printf("| %s | %.5f | %.5f | %s |\n", name, a, b, better ? "yes" : "NO");
  };
  const char* const side[2] = {"left", "right"};
  for (int c = 0; c < 2; ++c) {
    std::string n = side[c];
    line((n + " fx [px]").c_str(), ours.fx[c], cv_score.fx[c]);
    line((n + " fy [px]").c_str(), ours.fy[c], cv_score.fy[c]);
    line((n + " cx [px]").c_str(), ours.cx[c], cv_score.cx[c]);
    line((n + " cy [px]").c_str(), ours.cy[c], cv_score.cy[c]);
    line((n + " distortion effect rms [px]").c_str(), ours.distortion_rms[c],
         cv_score.distortion_rms[c]);
  }
  line("right_from_left translation [mm]", ours.t_mm, cv_score.t_mm);
  line("right_from_left rotation [deg]", ours.r_deg, cv_score.r_deg);
  std::printf("\n| time [s] | ours | OpenCV |\n|---|---|---|\n");
  std::printf("| views used | %d | %d |\n", ours.views, cv_score.views);
  std::printf("| detection (%d images) | %.3f | %.3f |\n", 2 * views, ours.detect_s,
              cv_score.detect_s);
  std::printf("| calibration | %.3f | %.3f |\n", ours.calibrate_s, cv_score.calibrate_s);
  const double total_ours = ours.detect_s + ours.calibrate_s;
  const double total_cv = cv_score.detect_s + cv_score.calibrate_s;
  std::printf("| total | %.3f | %.3f |\n", total_ours, total_cv);
  std::printf("\ntime ratio ours / OpenCV = %.3f; ours less accurate on %d of 12 errors\n",
              total_cv > 0 ? total_ours / total_cv : 0.0, worse);
  return ours.ok && cv_score.ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  int width = 2560, height = 2048, views = 60;
  std::uint64_t seed = 1;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string name = argv[i];
    const long long value = std::atoll(argv[i + 1]);
    if (name == "--width")
      width = static_cast<int>(value);
    else if (name == "--height")
      height = static_cast<int>(value);
    else if (name == "--views")
      views = static_cast<int>(value);
    else if (name == "--seed")
      seed = static_cast<std::uint64_t>(value);
    else {
      std::cerr << "unknown option " << name << " (expected --width, --height, --views, --seed)\n";
      return 2;
    }
  }
  if (argc % 2 == 0 || width < 320 || height < 256 || views < 6) {
    std::cerr
        << "usage: stereo_calibration_bench [--width W --height H] [--views N >= 6] [--seed S]\n";
    return 2;
  }
  try {
    return Run(width, height, views, seed);
  } catch (const std::exception& e) {
    std::cerr << "stereo_calibration_bench: " << e.what() << "\n";
    return 1;
  }
}

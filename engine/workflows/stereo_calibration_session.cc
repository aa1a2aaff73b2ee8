// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/workflows/stereo_calibration_session.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <opencv2/aruco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "engine/calibration/calibration_io.h"
#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"

namespace waymark::workflows {
using namespace waymark::calibration;  // the calibration vocabulary, used throughout

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

std::string Size(int w, int h) { return std::to_string(w) + " x " + std::to_string(h); }

cv::Mat ToMat(const Image8& image) {
  return cv::Mat(image.height, image.width, CV_8UC1,
                 const_cast<std::uint8_t*>(image.pixels.data()));
}

std::vector<std::uint8_t> EncodePng(const Image8& image) {
  std::vector<std::uint8_t> bytes;
  if (!cv::imencode(".png", ToMat(image), bytes)) {
    throw EnvironmentError(EnvironmentKind::kFileSystem, "cannot encode a view as PNG");
  }
  return bytes;
}

CameraViewFeedback FeedbackOf(const BoardDetection& d) {
  CameraViewFeedback f;
  f.loaded = true;
  f.found = d.found;
  f.points = static_cast<int>(d.observation.point_ids.size());
  f.message = d.message;
  return f;
}

double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

// RMS over the right marks of `observation` of their distance from where `right_from_left`
// puts the left camera's plate pose.
double TransferRms(const CameraModel& right, const Pose& right_from_left,
                   const Pose& left_from_plate, const std::vector<Eigen::Vector3d>& points,
                   const PlateObservation& observation) {
  double sum = 0.0;
  int count = 0;
  const Pose right_from_plate = right_from_left * left_from_plate;
  for (std::size_t k = 0; k < observation.point_ids.size(); ++k) {
    const auto pixel = right.Project(right_from_plate *
                                     points[static_cast<std::size_t>(observation.point_ids[k])]);
    if (!pixel) continue;
    sum += (*pixel - observation.pixels[k]).squaredNorm();
    ++count;
  }
  return count > 0 ? std::sqrt(sum / count) : 0.0;
}

// Per view (0 where the pair is not used in both mono solves): how far the right camera's marks
// lie from where the left camera's plate pose puts them, through the right_from_left of the
// single pair that explains the most pairs best (its median over pairs is the smallest). A pair
// whose two images were taken at different moments stands out by far; the joint solve cannot
// tell it, since each camera alone fits its image well.
std::vector<double> PairDisagreements(const StereoCalibrationResult& r, const CaptureDetections& d,
                                      const std::vector<Eigen::Vector3d>& points) {
  std::vector<double> out(d.left.size(), 0.0);
  std::vector<int> pairs;
  std::vector<Pose> samples;
  for (std::size_t v = 0; v < d.left.size(); ++v) {
    const ViewReport& l = r.left_initial.views[v];
    const ViewReport& rr = r.right_initial.views[v];
    if (!l.used || !rr.used) continue;
    pairs.push_back(static_cast<int>(v));
    samples.push_back(rr.camera_from_plate.WithFrames({}, {}) *
                      l.camera_from_plate.WithFrames({}, {}).inverse());
  }
  if (pairs.size() < 3) return out;
  const CameraModel& right = r.right_initial.camera;
  const auto errors_for = [&](const Pose& right_from_left) {
    std::vector<double> errors;
    for (const int v : pairs) {
      errors.push_back(TransferRms(
          right, right_from_left,
          r.left_initial.views[static_cast<std::size_t>(v)].camera_from_plate.WithFrames({}, {}),
          points, d.right[static_cast<std::size_t>(v)].observation));
    }
    return errors;
  };
  double best_median = std::numeric_limits<double>::infinity();
  std::vector<double> best;
  for (const Pose& sample : samples) {
    std::vector<double> errors = errors_for(sample);
    const double median = Median(errors);
    if (median < best_median) {
      best_median = median;
      best = std::move(errors);
    }
  }
  for (std::size_t k = 0; k < pairs.size(); ++k) out[static_cast<std::size_t>(pairs[k])] = best[k];
  return out;
}

// Overall RMS of one camera's used views of a solve.
double CameraRms(const std::vector<ViewReport>& views) {
  double sum = 0.0;
  int points = 0;
  for (const ViewReport& v : views) {
    if (!v.used) continue;
    sum += v.rms_px * v.rms_px * v.points;
    points += v.points;
  }
  return points > 0 ? std::sqrt(sum / points) : 0.0;
}

// RMS distance of corresponding points from their epipolar lines, over the used pairs.
double EpipolarRms(const StereoRig& rig, const CaptureDetections& d,
                   const std::vector<ViewOutcome>& views) {
  double sum = 0.0;
  int count = 0;
  for (const ViewOutcome& v : views) {
    if (!v.used_left || !v.used_right) continue;
    const PlateObservation& l = d.left[static_cast<std::size_t>(v.view)].observation;
    const PlateObservation& r = d.right[static_cast<std::size_t>(v.view)].observation;
    for (std::size_t i = 0; i < l.point_ids.size(); ++i) {
      const auto it = std::find(r.point_ids.begin(), r.point_ids.end(), l.point_ids[i]);
      if (it == r.point_ids.end()) continue;
      const double e = rig.EpipolarDistancePx(
          l.pixels[i], r.pixels[static_cast<std::size_t>(it - r.point_ids.begin())]);
      if (!std::isfinite(e)) continue;
      sum += e * e;
      ++count;
    }
  }
  return count > 0 ? std::sqrt(sum / count) : 0.0;
}

std::string Rules(const StereoCalibrationSessionOptions& o, bool stereo) {
  std::string text = "(rules: RMS <= " + Fixed(o.good_rms_px, 2) + " px";
  if (stereo) text += ", rectification error <= " + Fixed(o.good_rectification_px, 2) + " px";
  text += ", >= " + std::to_string(o.recommended_views) +
          " views used, coverage >= " + Fixed(o.good_coverage, 2);
  if (stereo) {
    text += ", stereo RMS <= " + Fixed(o.max_stereo_to_mono_rms, 1) + " x each camera's own";
  }
  return text + ")";
}

void AddRmsRule(Verdict& verdict, const std::string& rule, double rms, double limit,
                const std::string& what) {
  const bool ok = rms <= limit;
  verdict.Add(
      {ok ? VerdictLevel::kGood : VerdictLevel::kNotGoodEnough, rule, "session option good_rms_px",
       rms, limit, "px",
       what + " reprojection RMS " + Fixed(rms, 3) + " px " +
           (ok ? "is within " + Fixed(limit, 2) + " px"
               : "is above " + Fixed(limit, 2) + " px: check focus, lighting and the plate file")});
}

void AddViewsRule(Verdict& verdict, int used, int limit, const std::string& where) {
  const bool ok = used >= limit;
  verdict.Add({ok ? VerdictLevel::kGood : VerdictLevel::kNotGoodEnough, "calibration.views_used",
               "session option recommended_views", static_cast<double>(used),
               static_cast<double>(limit), "views",
               std::to_string(used) + " views used" + where +
                   (ok ? " (at least " + std::to_string(limit) + ")"
                       : "; capture at least " + std::to_string(limit))});
}

void AddCoverageRule(Verdict& verdict, const CoverageReport& coverage, double limit,
                     const std::string& which) {
  const bool ok = coverage.score >= limit;
  std::string message = which + " coverage score " + Fixed(coverage.score, 2) +
                        (ok ? " (at least " : " is below ") + Fixed(limit, 2);
  if (!ok && !coverage.advice.empty()) message += ". " + Join(coverage.advice, " ");
  verdict.Add({ok ? VerdictLevel::kGood : VerdictLevel::kNotGoodEnough, "coverage." + which,
               "session option good_coverage (calibration_quality.h)", coverage.score, limit, "",
               message + (ok ? ")" : "")});
}

std::string CoverageLine(const std::string& which, const CoverageReport& c) {
  return which + " coverage: score " + Fixed(c.score, 2) + " (image area " +
         Fixed(100.0 * c.area_fraction, 0) + " %, tilt range about x " +
         Fixed(c.tilt_x_range_deg, 0) + " deg, about y " + Fixed(c.tilt_y_range_deg, 0) + " deg)\n";
}

std::string CameraLine(const std::string& title, const CameraModel& c,
                       const std::vector<double>& std) {
  const std::vector<double> p = c.Parameters();
  const char* names[CameraModel::kParameterCount] = {"fx", "fy", "cx", "cy", "skew",
                                                     "k1", "k2", "k3", "p1", "p2"};
  std::string out = title + ":";
  for (int k = 0; k < CameraModel::kParameterCount; ++k) {
    if (k == 4) continue;  // skew is fixed at 0
    const auto i = static_cast<std::size_t>(k);
    out += std::string(" ") + names[k] + " " + Fixed(p[i], k < 4 ? 2 : 5);
    if (static_cast<int>(std.size()) == CameraModel::kParameterCount && std[i] > 0.0) {
      out += " ±" + Fixed(std[i], k < 4 ? 2 : 5);
    }
  }
  return out + "\n";
}

store::CameraParameters ToParameters(const CameraModel& camera) {
  store::CameraParameters p;
  p.width_px = camera.width();
  p.height_px = camera.height();
  const Eigen::Matrix3d k = camera.K();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) p.camera_matrix[static_cast<std::size_t>(3 * r + c)] = k(r, c);
  }
  const Distortion& d = camera.distortion();
  p.distortion = {d.k1, d.k2, d.p1, d.p2, d.k3};
  return p;
}

CalibrationFileVerdict ToFileVerdict(const Verdict& verdict) {
  CalibrationFileVerdict out;
  out.level = std::string(ToString(verdict.level()));
  for (const VerdictReason& r : verdict.reasons()) {
    out.reasons.push_back(
        {std::string(ToString(r.level)), r.rule, r.source, r.value, r.limit, r.unit, r.message});
  }
  return out;
}

std::vector<std::uint8_t> ReadBytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw EnvironmentError(EnvironmentKind::kFileSystem, "cannot read " + file.string());
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// What a detector finds in an image whatever the plate file says, in plain words.
std::string ProbeImage(const Image8& image) {
  const cv::Mat mat = ToMat(image);
  std::vector<std::string> seen;
  // The circle-mark plate first: the chessboard search also "finds" grids in its marks.
  const PlateDetection circle = DetectCirclePlate(image, CirclePlate{});
  if (circle.found) {
    seen.push_back("a circle-mark plate with a dark frame (" + std::to_string(circle.marks.size()) +
                   " marks)");
  }
  cv::Mat corners;
  cv::Mat meta;
  try {
    // Grown from a small seed grid (CALIB_CB_LARGER); exhaustive and normalised, as that finds
    // the whole board where the quick search stops at a part of it.
    cv::Size best;
    for (const cv::Size seed : {cv::Size(4, 4), cv::Size(3, 3)}) {
      if (circle.found) break;
      if (cv::findChessboardCornersSB(
              mat, seed, corners,
              cv::CALIB_CB_LARGER | cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_NORMALIZE_IMAGE, meta) &&
          meta.total() > static_cast<std::size_t>(best.area())) {
        best = meta.size();
      }
    }
    if (best.area() > 0) {
      seen.push_back("a chessboard with " + Size(best.width, best.height) + " inner corners (" +
                     Size(best.width + 1, best.height + 1) + " squares)");
    }
  } catch (const cv::Exception&) {
  }
  int best_count = 0;
  std::string best_name;
  std::vector<int> best_ids;
  const std::pair<const char*, int> kDictionaries[] = {
      {"DICT_4X4_50", cv::aruco::DICT_4X4_50},
      {"DICT_5X5_100", cv::aruco::DICT_5X5_100},
      {"DICT_6X6_250", cv::aruco::DICT_6X6_250},
      {"DICT_7X7_250", cv::aruco::DICT_7X7_250},
      {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL},
      {"DICT_APRILTAG_36h11", cv::aruco::DICT_APRILTAG_36h11},
      {"DICT_APRILTAG_16h5", cv::aruco::DICT_APRILTAG_16h5}};
  for (const auto& [name, id] : kDictionaries) {
    std::vector<std::vector<cv::Point2f>> marker_corners;
    std::vector<int> ids;
    try {
      cv::aruco::detectMarkers(mat, cv::aruco::getPredefinedDictionary(id), marker_corners, ids);
    } catch (const cv::Exception&) {
      continue;
    }
    // 16h5 finds false markers in almost anything: ask for several.
    const int needed = std::string(name) == "DICT_APRILTAG_16h5" ? 4 : 2;
    if (static_cast<int>(ids.size()) >= needed && static_cast<int>(ids.size()) > best_count) {
      best_count = static_cast<int>(ids.size());
      best_name = name;
      best_ids = ids;
    }
  }
  if (best_count > 0) {
    std::sort(best_ids.begin(), best_ids.end());
    seen.push_back(std::to_string(best_count) + " ArUco markers of " + best_name + " (ids " +
                   std::to_string(best_ids.front()) + " to " + std::to_string(best_ids.back()) +
                   ")");
  }
  if (seen.empty()) {
    return "no chessboard corners, no ArUco markers and no circle-mark plate; is the plate in "
           "the image, in focus and well exposed?";
  }
  return Join(seen, " and ");
}

}  // namespace

std::vector<std::string> StereoCalibrationSessionOptions::Validate() const {
  std::vector<std::string> problems = calibration.calibration.Validate();
  for (std::string& p : detection.board.Validate()) problems.push_back("board." + p);
  const ProblemCollector check{problems};
  check(good_rms_px > 0.0, "good_rms_px", good_rms_px, "must be > 0");
  check(good_rectification_px > 0.0, "good_rectification_px", good_rectification_px, "must be > 0");
  check(recommended_views >= 1, "recommended_views", recommended_views, "must be >= 1");
  check(good_coverage >= 0.0 && good_coverage <= 1.0, "good_coverage", good_coverage,
        "must be in [0, 1]");
  check(disagreement_factor > 1.0, "disagreement_factor", disagreement_factor, "must be > 1");
  check(min_disagreement_px > 0.0, "min_disagreement_px", min_disagreement_px, "must be > 0");
  check(max_stereo_to_mono_rms > 1.0, "max_stereo_to_mono_rms", max_stereo_to_mono_rms,
        "must be > 1");
  return problems;
}

const StereoRig& StereoCalibrationSessionResult::rig() const {
  Require(solved && cameras == SessionCameras::kStereo && stereo.rig.has_value(),
          "rig() of a result that is not a solved stereo calibration");
  return *stereo.rig;
}

StereoCalibrationSession::StereoCalibrationSession(PlateDescription plate,
                                                   StereoCalibrationSessionOptions options,
                                                   store::Store* store)
    : plate_(std::move(plate)),
      options_(std::move(options)),
      store_(store),
      left_boards_(plate_, options_.detection.board, options_.detection.circle),
      right_boards_(plate_, options_.detection.board, options_.detection.circle) {
  ThrowIfProblems("stereo calibration options", options_.Validate());
}

const ViewFeedback& StereoCalibrationSession::AddView(const FramePair& pair) {
  if (!directory_.empty()) {
    ThrowBadInput("this session holds a capture directory; start a new session for live views");
  }
  const std::string name = "live pair " + std::to_string(feedback_.size());
  if (pair.left.width != pair.right.width || pair.left.height != pair.right.height) {
    ThrowBadInput(name + ": the left image is " + Size(pair.left.width, pair.left.height) +
                  " but the right one " + Size(pair.right.width, pair.right.height) +
                  "; both cameras must deliver the same size");
  }
  if (detections_.width != 0 &&
      (pair.left.width != detections_.width || pair.left.height != detections_.height)) {
    ThrowBadInput(name + ": images are " + Size(pair.left.width, pair.left.height) +
                  " but the first views were " + Size(detections_.width, detections_.height) +
                  "; keep the camera resolution fixed during a calibration");
  }
  const auto start = Clock::now();
  const ViewFeedback& f = Append(pair.left, pair.right, name);
  detection_seconds_ += Seconds(start);
  return f;
}

const ViewFeedback& StereoCalibrationSession::GrabView(CameraPair& cameras) {
  return AddView(cameras.Grab());
}

const ViewFeedback& StereoCalibrationSession::Append(const Image8& left, const Image8& right,
                                                     const std::string& name) {
  detections_.width = left.width;
  detections_.height = left.height;
  const bool circle = plate_.kind == PlateKind::kCircleMarks;
  PlateDetection left_circle;
  PlateDetection right_circle;
  detections_.left.push_back(
      DetectCaptureImage(left, plate_, options_.detection, &left_circle, &left_boards_));
  detections_.right.push_back(
      DetectCaptureImage(right, plate_, options_.detection, &right_circle, &right_boards_));
  if (circle) {
    detections_.left_circle.push_back(std::move(left_circle));
    detections_.right_circle.push_back(std::move(right_circle));
  }
  if (options_.keep_images) {
    left_png_.push_back(EncodePng(left));
    right_png_.push_back(EncodePng(right));
  }
  if (!first_left_) first_left_ = left;
  ViewFeedback f;
  f.view = static_cast<int>(feedback_.size());
  f.left_name = name + " (left)";
  f.right_name = name + " (right)";
  f.left = FeedbackOf(detections_.left.back());
  f.right = FeedbackOf(detections_.right.back());
  feedback_.push_back(f);
  return feedback_.back();
}

const std::vector<ViewFeedback>& StereoCalibrationSession::AddCaptureDirectory(
    const std::filesystem::path& directory, SessionCameras cameras, const CancellationToken& cancel,
    ProgressSink& progress) {
  if (!feedback_.empty()) {
    ThrowBadInput("this session already holds " + std::to_string(feedback_.size()) +
                  " views; start a new session for a capture directory");
  }
  const auto start = Clock::now();
  const CaptureManifest manifest = LoadCaptureManifest(directory);
  const CaptureCameras which = cameras == SessionCameras::kLeft    ? CaptureCameras::kLeft
                               : cameras == SessionCameras::kRight ? CaptureCameras::kRight
                                                                   : CaptureCameras::kBoth;
  // DetectCapture checks every image's size before it detects anything.
  detections_ =
      DetectCapture(directory, manifest, plate_, which, options_.detection, cancel, progress);
  directory_ = directory;
  files_ = manifest.views;
  source_ = manifest.source;
  for (std::size_t i = 0; i < manifest.views.size(); ++i) {
    ViewFeedback f;
    f.view = static_cast<int>(i);
    f.left_name = manifest.views[i].left;
    f.right_name = manifest.views[i].right;
    if (which != CaptureCameras::kRight) f.left = FeedbackOf(detections_.left[i]);
    if (which != CaptureCameras::kLeft) f.right = FeedbackOf(detections_.right[i]);
    feedback_.push_back(f);
  }
  detection_seconds_ += Seconds(start);
  return feedback_;
}

CoverageReport StereoCalibrationSession::Coverage(bool left_camera,
                                                  const std::optional<CameraModel>& camera) const {
  const int w = std::max(detections_.width, 1);
  const int h = std::max(detections_.height, 1);
  // A 50-degree horizontal field of view: f = (w / 2) / tan(25 deg).
  const double f = 0.5 * w / std::tan(RadFromDeg(25.0));
  const CameraModel nominal(w, h, Intrinsics{f, f, 0.5 * (w - 1), 0.5 * (h - 1), 0.0},
                            Distortion{});
  return AssessCoverage(camera.value_or(nominal), plate_.Points(),
                        Observations(left_camera ? detections_.left : detections_.right));
}

std::string StereoCalibrationSession::DetectionReport(SessionCameras cameras) const {
  struct Group {
    std::string first;  // "view 3 left (file)"
    int count = 0;
  };
  std::vector<std::pair<std::string, Group>> groups;  // by message, in order of appearance
  int found = 0;
  int looked = 0;
  for (const ViewFeedback& v : feedback_) {
    const auto note = [&](const CameraViewFeedback& c, const char* side, const std::string& file) {
      if (!c.loaded) return;
      ++looked;
      if (c.found) {
        ++found;
        return;
      }
      auto it = std::find_if(groups.begin(), groups.end(),
                             [&](const auto& g) { return g.first == c.message; });
      if (it == groups.end()) {
        groups.push_back(
            {c.message,
             Group{"view " + std::to_string(v.view) + " " + side + " (" + file + ")", 0}});
        it = std::prev(groups.end());
      }
      ++it->second.count;
    };
    if (cameras != SessionCameras::kRight) note(v.left, "left", v.left_name);
    if (cameras != SessionCameras::kLeft) note(v.right, "right", v.right_name);
  }
  std::string out;
  if (groups.empty()) return "  plate found in every image\n";
  out +=
      "  plate found in " + std::to_string(found) + " of " + std::to_string(looked) + " images\n";
  for (const auto& [message, group] : groups) {
    out += "  " + group.first + ": " + message;
    if (group.count > 1) {
      out += "; the same in " + std::to_string(group.count - 1) + " other image" +
             (group.count > 2 ? "s" : "");
    }
    out += "\n";
  }
  if (found == 0 && looked > 0) out += PlateMismatchAdvice(cameras);
  return out;
}

std::string StereoCalibrationSession::PlateMismatchAdvice(SessionCameras cameras) const {
  std::string file;
  std::optional<Image8> image;
  if (!directory_.empty() && !files_.empty()) {
    file = cameras == SessionCameras::kRight ? files_[0].right : files_[0].left;
    try {
      image = LoadGreyImage(directory_ / file);
    } catch (const std::exception&) {
    }
  } else if (first_left_) {
    file = "live pair 0 (left)";
    image = first_left_;
  }
  std::string text = "  No image shows the plate described by " + plate_.name() + " (" +
                     ToString(plate_.kind) +
                     "): the plate description is probably wrong (another size, kind or "
                     "dictionary than the printed plate).\n";
  if (image) text += "  In " + file + " the detectors see instead: " + ProbeImage(*image) + "\n";
  return text;
}

StereoCalibrationSessionResult StereoCalibrationSession::Solve(SessionCameras cameras,
                                                               const CancellationToken& cancel,
                                                               ProgressSink& progress) {
  const auto start = Clock::now();
  StereoCalibrationSessionResult result;
  result.cameras = cameras;
  result.width = detections_.width;
  result.height = detections_.height;
  const auto points = plate_.Points();
  const std::size_t n = feedback_.size();
  const bool stereo = cameras == SessionCameras::kStereo;
  const auto fail = [&](CalibrationStatus status, const std::string& message,
                        const std::string& rule) {
    result.status = status;
    result.message = message;
    result.verdict.Add(
        {VerdictLevel::kNotGoodEnough, rule, "engine/calibration", 0.0, 0.0, "", message});
    result.seconds = detection_seconds_ + Seconds(start);
    progress.Report(1.0, "calibration failed");
    return result;
  };
  if (n == 0) {
    return fail(CalibrationStatus::kTooFewViews, "no views yet: add views before solving",
                "calibration.views");
  }
  int found = 0;
  for (const ViewFeedback& v : feedback_) {
    if (cameras != SessionCameras::kRight && v.left.found) ++found;
    if (cameras != SessionCameras::kLeft && v.right.found) ++found;
  }
  if (found == 0) {
    return fail(CalibrationStatus::kTooFewViews,
                "the plate was found in none of the " + std::to_string(n) +
                    " views: the plate description " + plate_.name() +
                    " probably does not match the printed plate (see the detection report)",
                "plate.description");
  }

  if (!stereo) {
    const bool left = cameras == SessionCameras::kLeft;
    result.mono =
        CalibrateMonoCapture(detections_, plate_, left, options_.calibration, cancel, progress);
    const MonoCalibrationResult& r = result.mono;
    if (!r.IsUsable()) return fail(r.status, r.message, "calibration.solve");
    result.solved = true;
    result.status = r.status;
    result.rms_px = r.rms_px;
    (left ? result.rms_left_px : result.rms_right_px) = r.rms_px;
    int used = 0;
    for (const ViewReport& v : r.views) {
      ViewOutcome o;
      o.view = v.view;
      (left ? o.used_left : o.used_right) = v.used;
      (left ? o.left_points : o.right_points) = v.points;
      (left ? o.left_rms_px : o.right_rms_px) = v.rms_px;
      o.outlier = v.outlier;
      o.status = !v.used ? "not used: " + v.reason : v.outlier ? "OUTLIER: " + v.reason : "ok";
      if (v.used) ++used;
      if (v.outlier) {
        result.verdict.Add({VerdictLevel::kUsable, "calibration.outlier_view",
                            "CalibrationOptions::outlier_view_factor", v.rms_px, 0.0, "px",
                            "view " + std::to_string(v.view) + " is an outlier (" + v.reason +
                                "); retake or delete it"});
      }
      result.views.push_back(o);
    }
    const std::string which = left ? "left" : "right";
    AddRmsRule(result.verdict, "mono.rms_px", r.rms_px, options_.good_rms_px, which + " camera");
    AddViewsRule(result.verdict, used, options_.recommended_views, "");
    const CoverageReport coverage = Coverage(left, r.camera);
    AddCoverageRule(result.verdict, coverage, options_.good_coverage, which);
    (left ? result.left_coverage : result.right_coverage) = coverage;
    result.seconds = detection_seconds_ + Seconds(start);
    progress.Report(1.0, "calibrated");
    return result;
  }

  SubProgress first_progress(progress, 0.0, 0.6);
  StereoCalibrationResult r =
      CalibrateStereoCapture(detections_, plate_, options_.calibration, cancel, first_progress);
  if (!r.IsUsable()) return fail(r.status, r.message, "calibration.solve");

  // Pairs on which the two cameras disagree: left out, and the rig solved again without them.
  const std::vector<double> disagreement = PairDisagreements(r, detections_, points);
  std::vector<double> paired;
  for (std::size_t v = 0; v < n; ++v) {
    if (r.left_initial.views[v].used && r.right_initial.views[v].used) {
      paired.push_back(disagreement[v]);
    }
  }
  const double median = Median(paired);
  const double limit =
      std::max(options_.disagreement_factor * median, options_.min_disagreement_px);
  std::vector<int> disagreeing;
  for (std::size_t v = 0; v < n; ++v) {
    if (disagreement[v] > limit) disagreeing.push_back(static_cast<int>(v));
  }
  CaptureDetections solved_detections = detections_;
  if (!disagreeing.empty() && options_.leave_out_disagreeing_pairs) {
    for (const int v : disagreeing) {
      for (auto* side : {&solved_detections.left, &solved_detections.right}) {
        BoardDetection& d = (*side)[static_cast<std::size_t>(v)];
        d.found = false;
        d.observation = {};
      }
    }
    SubProgress second_progress(progress, 0.6, 1.0);
    StereoCalibrationResult again = CalibrateStereoCapture(
        solved_detections, plate_, options_.calibration, cancel, second_progress);
    if (again.IsUsable()) {
      r = std::move(again);
      result.disagreeing_pairs = disagreeing;
    } else {
      solved_detections = detections_;
      result.verdict.Add({VerdictLevel::kUsable, "stereo.disagreeing_pairs", "session", 0.0, 0.0,
                          "",
                          "leaving out the pairs the cameras disagree on leaves too few "
                          "views (" +
                              again.message + "); they stayed in the solve"});
    }
  }
  for (const int v : disagreeing) {
    const bool left_out =
        std::find(result.disagreeing_pairs.begin(), result.disagreeing_pairs.end(), v) !=
        result.disagreeing_pairs.end();
    result.verdict.Add(
        {left_out ? VerdictLevel::kGood : VerdictLevel::kUsable, "stereo.pair_disagreement",
         "session options disagreement_factor and min_disagreement_px",
         disagreement[static_cast<std::size_t>(v)], limit, "px",
         "view " + std::to_string(v) +
             ": the two cameras do not agree on this view (not taken at the same moment?): the "
             "right image's marks lie " +
             Fixed(disagreement[static_cast<std::size_t>(v)], 1) +
             " px from where the left image puts them (other pairs: median " + Fixed(median, 2) +
             " px); " + (left_out ? "left out of the solve" : "retake it")});
  }

  result.stereo = std::move(r);
  const StereoCalibrationResult& s = result.stereo;
  result.solved = true;
  result.status = s.status;
  result.rms_px = s.rms_px;
  result.rms_left_px = s.left_initial.rms_px;
  result.rms_right_px = s.right_initial.rms_px;
  int used = 0;
  for (std::size_t v = 0; v < n; ++v) {
    const ViewReport& l = s.left_views[v];
    const ViewReport& rr = s.right_views[v];
    ViewOutcome o;
    o.view = static_cast<int>(v);
    o.used_left = l.used;
    o.used_right = rr.used;
    o.outlier = l.outlier || rr.outlier;
    o.left_points = static_cast<int>(detections_.left[v].observation.point_ids.size());
    o.right_points = static_cast<int>(detections_.right[v].observation.point_ids.size());
    o.left_rms_px = l.rms_px;
    o.right_rms_px = rr.rms_px;
    o.disagreement_px = disagreement[v];
    o.left_out = std::find(result.disagreeing_pairs.begin(), result.disagreeing_pairs.end(),
                           o.view) != result.disagreeing_pairs.end();
    const std::string& why = !l.reason.empty() ? l.reason : rr.reason;
    if (o.left_out) {
      o.status =
          "left out: the two cameras do not agree on this view (not taken at the same "
          "moment?)";
    } else if (l.used && rr.used) {
      o.status = l.outlier    ? "OUTLIER: " + l.reason
                 : rr.outlier ? "OUTLIER (right): " + rr.reason
                              : "ok";
      ++used;
    } else if (l.used) {
      o.status =
          "left only (right: " +
          (!detections_.right[v].found || rr.reason.empty() ? "plate not found" : rr.reason) + ")";
    } else if (rr.used) {
      o.status = "right only (left: " +
                 (!detections_.left[v].found || l.reason.empty() ? "plate not found" : l.reason) +
                 ")";
    } else {
      o.status = "not used: " + (why.empty() ? "plate not found" : why);
    }
    if (o.outlier && !o.left_out) {
      result.verdict.Add({VerdictLevel::kUsable, "calibration.outlier_view",
                          "CalibrationOptions::outlier_view_factor", std::max(l.rms_px, rr.rms_px),
                          0.0, "px",
                          "view " + std::to_string(v) + " is an outlier (" +
                              (l.outlier ? l.reason : rr.reason) + "); retake or delete it"});
    }
    result.views.push_back(o);
  }

  const StereoRig& rig = *s.rig;
  AddRmsRule(result.verdict, "stereo.rms_px", s.rms_px, options_.good_rms_px, "stereo");
  {
    const bool ok = s.rectification_error_px <= options_.good_rectification_px;
    result.verdict.Add(
        {ok ? VerdictLevel::kGood : VerdictLevel::kNotGoodEnough, "stereo.rectification_px",
         "thesis Eq. 39 (0.071 px reached); session option good_rectification_px",
         s.rectification_error_px, options_.good_rectification_px, "px",
         "rectification error " + Fixed(s.rectification_error_px, 3) + " px " +
             (ok ? "is within " : "is above ") + Fixed(options_.good_rectification_px, 2) + " px"});
  }
  {
    // Each camera alone fits well but the two together do not: the cameras did not see the same
    // moments (no common trigger) or moved against each other during the capture.
    const double own = std::max(result.rms_left_px, result.rms_right_px);
    const double ratio = own > 0.0 ? s.rms_px / own : 0.0;
    const bool ok = ratio <= options_.max_stereo_to_mono_rms || s.rms_px <= options_.good_rms_px;
    result.verdict.Add(
        {ok ? VerdictLevel::kGood : VerdictLevel::kNotGoodEnough, "stereo.rms_vs_mono",
         "session option max_stereo_to_mono_rms", ratio, options_.max_stereo_to_mono_rms, "",
         "each camera alone " + Fixed(result.rms_left_px, 2) + " / " +
             Fixed(result.rms_right_px, 2) + " px, stereo " + Fixed(s.rms_px, 2) + " px" +
             (ok ? ""
                 : ": the cameras do not agree with each other; are they triggered together "
                   "(synchronised), and was the rig rigid during the capture?")});
  }
  {
    // The right camera's centre in the left camera frame: +x (to the right in the image) for a
    // correctly labelled pair (stereo_rig.h; the simulator's rigs and thesis Table 9).
    const double x_mm = MmFromM(rig.right_from_left().inverse().translation().x());
    if (x_mm < 0.0) {
      result.verdict.Add({VerdictLevel::kUsable, "stereo.right_camera_side",
                          "stereo_rig.h convention: the right camera lies at +x of the left", x_mm,
                          0.0, "mm",
                          "the right camera lies " + Fixed(-x_mm, 1) +
                              " mm to the LEFT of the left camera: left and right are probably "
                              "swapped in the capture (manifest or cabling); swap them and "
                              "calibrate again"});
    }
  }
  AddViewsRule(result.verdict, used, options_.recommended_views, " in both cameras");
  result.left_coverage = AssessCoverage(rig.left(), points, Observations(solved_detections.left));
  result.right_coverage =
      AssessCoverage(rig.right(), points, Observations(solved_detections.right));
  AddCoverageRule(result.verdict, *result.left_coverage, options_.good_coverage, "left");
  AddCoverageRule(result.verdict, *result.right_coverage, options_.good_coverage, "right");
  result.seconds = detection_seconds_ + Seconds(start);
  progress.Report(1.0, "calibrated");
  return result;
}

std::string StereoCalibrationSession::Report(const StereoCalibrationSessionResult& r) const {
  std::ostringstream out;
  const bool stereo = r.cameras == SessionCameras::kStereo;
  const std::string camera = r.cameras == SessionCameras::kLeft ? "left" : "right";
  if (stereo) {
    out << "Stereo calibration: ";
  } else {
    out << "Mono calibration of the " << camera << " camera: ";
  }
  out << feedback_.size() << " views (" << detections_.width << " x " << detections_.height
      << "), plate " << plate_.name() << " (" << ToString(plate_.kind) << ")\nDetection:\n"
      << DetectionReport(r.cameras);
  if (!r.solved) {
    out << "\nCalibration failed (" << ToString(r.status) << "): " << r.message << "\n";
    return out.str();
  }
  out << "\n| view | "
      << (stereo ? "left points | left RMS [px] | right points | right RMS [px] | pair [px]"
                 : "points | RMS [px]")
      << " | status |\n|---|---|---|" << (stereo ? "---|---|---|" : "") << "---|\n";
  for (const ViewOutcome& v : r.views) {
    out << "| " << v.view << " | ";
    if (stereo || r.cameras == SessionCameras::kLeft) {
      out << v.left_points << " | " << (v.used_left ? Fixed(v.left_rms_px, 3) : "-");
    }
    if (stereo) out << " | ";
    if (stereo || r.cameras == SessionCameras::kRight) {
      out << v.right_points << " | " << (v.used_right ? Fixed(v.right_rms_px, 3) : "-");
    }
    if (stereo) out << " | " << (v.disagreement_px > 0.0 ? Fixed(v.disagreement_px, 2) : "-");
    out << " | " << v.status << " |\n";
  }
  out << "\n";
  if (stereo) {
    const StereoCalibrationResult& s = r.stereo;
    const StereoRig& rig = r.rig();
    // The joint solve's own deviations are the ± (its plate poses are shared between cameras).
    out << CameraLine(
               "Left camera", rig.left(),
               s.left_parameter_std.empty() ? s.left_initial.parameter_std : s.left_parameter_std)
        << CameraLine("Right camera", rig.right(),
                      s.right_parameter_std.empty() ? s.right_initial.parameter_std
                                                    : s.right_parameter_std);
    const Vector6d e = rig.right_from_left().ToXyzMmEulerDeg();
    out << "right_from_left: x/y/z " << Fixed(e[0], 3) << " / " << Fixed(e[1], 3) << " / "
        << Fixed(e[2], 3) << " mm, a/b/g " << Fixed(e[3], 4) << " / " << Fixed(e[4], 4) << " / "
        << Fixed(e[5], 4) << " deg, baseline " << Fixed(MmFromM(rig.BaselineM()), 3) << " mm\n"
        << "Reprojection RMS: each camera alone left " << Fixed(r.rms_left_px, 4) << " px, right "
        << Fixed(r.rms_right_px, 4) << " px; stereo " << Fixed(s.rms_px, 4) << " px (left "
        << Fixed(CameraRms(s.left_views), 4) << ", right " << Fixed(CameraRms(s.right_views), 4)
        << ")\n"
        << "Mean error (Table 7): left " << Fixed(s.mean_error_left_px, 4) << " px, right "
        << Fixed(s.mean_error_right_px, 4) << " px\n"
        << "Rectification error (Eq. 39): " << Fixed(s.rectification_error_px, 4) << " px; best "
        << "single view (Eq. 40): view " << s.best_single_view << " with "
        << Fixed(s.best_single_view_rectification_error_px, 4) << " px\n";
    if (!r.disagreeing_pairs.empty()) {
      std::vector<std::string> ids;
      for (const int v : r.disagreeing_pairs) ids.push_back(std::to_string(v));
      out << "Left out (the cameras disagree on these pairs): views " << Join(ids, ", ") << "\n";
    }
  } else {
    const MonoCalibrationResult& m = r.mono;
    out << CameraLine(r.cameras == SessionCameras::kLeft ? "Left camera" : "Right camera", m.camera,
                      m.parameter_std)
        << "Mean error (Table 7): " << Fixed(m.mean_error_px, 4) << " px; RMS "
        << Fixed(m.rms_px, 4) << " px; noise estimate " << Fixed(m.noise_estimate_px, 4) << " px\n";
  }
  if (r.left_coverage) out << CoverageLine("left", *r.left_coverage);
  if (r.right_coverage) out << CoverageLine("right", *r.right_coverage);
  out << "\nVerdict: " << r.verdict.Report() << "  " << Rules(options_, stereo) << "\n";
  return out.str();
}

std::vector<std::uint8_t> StereoCalibrationSession::ImageBytes(int view, bool left) const {
  const auto v = static_cast<std::size_t>(view);
  if (!directory_.empty()) return ReadBytes(directory_ / (left ? files_[v].left : files_[v].right));
  const auto& images = left ? left_png_ : right_png_;
  return v < images.size() ? images[v] : std::vector<std::uint8_t>{};
}

store::StereoCalibrationId StereoCalibrationSession::Save(const StereoCalibrationSessionResult& r,
                                                          bool activate,
                                                          const std::string& rig_serial) {
  if (store_ == nullptr) ThrowBadInput("no store to save the calibration into (give --db PATH)");
  if (!r.solved || r.cameras != SessionCameras::kStereo) {
    ThrowBadInput("only a solved stereo calibration can be saved into the store");
  }
  const std::string serial = !rig_serial.empty() ? rig_serial
                             : !source_.empty()  ? source_
                                                 : "unknown rig";
  const StereoRig& rig = r.rig();
  store::StereoCalibrationRecord record;
  record.left = ToParameters(rig.left());
  record.right = ToParameters(rig.right());
  record.right_from_left = rig.right_from_left().WithFrames(Frame::RightCamera(), Frame::Camera());
  record.rms_px = r.rms_px;
  record.epipolar_rms_px = EpipolarRms(rig, detections_, r.views);
  record.notes = "verdict " + r.verdict.Headline() + "; rectification error (Eq. 39) " +
                 Fixed(r.stereo.rectification_error_px, 4) + " px; each camera alone " +
                 Fixed(r.rms_left_px, 4) + " / " + Fixed(r.rms_right_px, 4) + " px; plate " +
                 plate_.name();
  store::StereoCalibrationId id;
  store_->Atomically([&] {
    const auto existing = store_->CameraRigBySerial(serial);
    record.rig =
        existing
            ? existing->id
            : store_->AddCameraRig(store::CameraRigRecord{store::CameraRigId{}, serial, "", ""});
    for (const ViewOutcome& v : r.views) {
      store::StereoViewRecord view;
      view.view_index = v.view;
      if (directory_.empty() && !options_.keep_images) {
        // live views without their images: the record keeps the numbers only
      } else {
        view.left_image = store_->PutImage(ImageBytes(v.view, true));
        view.right_image = store_->PutImage(ImageBytes(v.view, false));
      }
      const double points =
          v.left_points * (v.used_left ? 1.0 : 0.0) + v.right_points * (v.used_right ? 1.0 : 0.0);
      const double sum = v.left_rms_px * v.left_rms_px * (v.used_left ? v.left_points : 0) +
                         v.right_rms_px * v.right_rms_px * (v.used_right ? v.right_points : 0);
      view.rms_px = points > 0.0 ? std::sqrt(sum / points) : 0.0;
      view.accepted = v.used_left && v.used_right && !v.outlier && !v.left_out;
      if (!view.accepted) view.rejection_reason = v.status;
      record.views.push_back(view);
    }
    id = store_->SaveStereoCalibration(record, activate);
  });
  return id;
}

std::vector<std::filesystem::path> StereoCalibrationSession::Export(
    const StereoCalibrationSessionResult& r, const SessionExportPaths& paths) const {
  Require(r.solved, "Export() of a result that was not solved");
  std::vector<std::filesystem::path> written;
  if (r.cameras == SessionCameras::kStereo) {
    const StereoRig& rig = r.rig();
    if (!paths.json.empty()) {
      StereoCalibrationFile file;
      file.rig = rig;
      file.rig_serial = source_;
      file.created_utc = store::FormatUtc(store::NowUtc());
      file.mean_error_left_px = r.stereo.mean_error_left_px;
      file.mean_error_right_px = r.stereo.mean_error_right_px;
      file.rectification_error_px = r.stereo.rectification_error_px;
      file.view_count =
          static_cast<int>(std::count_if(r.views.begin(), r.views.end(), [](const ViewOutcome& v) {
            return v.used_left && v.used_right;
          }));
      file.rms_left_px = r.rms_left_px;
      file.rms_right_px = r.rms_right_px;
      file.rms_px = r.rms_px;
      file.verdict = ToFileVerdict(r.verdict);
      SaveStereoCalibration(paths.json, file);
      written.push_back(paths.json);
    }
    if (!paths.opencv_yaml.empty()) {
      ExportOpenCvStereoYaml(paths.opencv_yaml, rig);
      written.push_back(paths.opencv_yaml);
    }
    if (!paths.ros_dir.empty()) {
      std::filesystem::create_directories(paths.ros_dir);
      ExportRosCameraInfo(paths.ros_dir / "left.yaml", rig, true, "left");
      ExportRosCameraInfo(paths.ros_dir / "right.yaml", rig, false, "right");
      written.push_back(paths.ros_dir / "left.yaml");
      written.push_back(paths.ros_dir / "right.yaml");
    }
    return written;
  }
  const MonoCalibrationResult& m = r.mono;
  if (!paths.json.empty()) {
    MonoCalibrationFile file;
    file.camera = m.camera;
    file.camera_name = r.cameras == SessionCameras::kLeft ? "left" : "right";
    file.parameter_std = m.parameter_std;
    file.rms_px = m.rms_px;
    file.mean_error_px = m.mean_error_px;
    for (const ViewReport& v : m.views) {
      file.views.push_back({v.view, v.used, v.outlier, v.reason, v.points, v.rms_px});
    }
    file.verdict = ToFileVerdict(r.verdict);
    SaveMonoCalibration(paths.json, file);
    written.push_back(paths.json);
  }
  if (!paths.opencv_yaml.empty()) {
    ExportOpenCvYaml(paths.opencv_yaml, m.camera);
    written.push_back(paths.opencv_yaml);
  }
  return written;
}

}  // namespace waymark::workflows

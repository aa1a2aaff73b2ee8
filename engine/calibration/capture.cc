// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/calibration/capture.h"

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "engine/calibration/stereo_perspective.h"
#include "engine/core/errors.h"
#include "engine/core/units.h"

namespace waymark::calibration {
namespace {

std::string Size(int w, int h) { return std::to_string(w) + " x " + std::to_string(h); }

Eigen::Vector3d ReadVector3(const nlohmann::json& v, const std::string& where) {
  if (!v.is_array() || v.size() != 3) ThrowBadInput(where + ": expected [x, y, z]");
  Eigen::Vector3d out;
  for (int k = 0; k < 3; ++k) {
    if (!v[k].is_number()) ThrowBadInput(where + ": expected numbers, got " + v[k].dump());
    out[k] = v[k].get<double>();
  }
  return out;
}

std::string ReadFileName(const nlohmann::json& view, const char* key, const std::string& where) {
  if (!view.contains(key)) ThrowBadInput(where + "." + key + ": missing (expected a file name)");
  if (!view[key].is_string() || view[key].get<std::string>().empty()) {
    ThrowBadInput(where + "." + key + ": expected a non-empty file name");
  }
  const std::string name = view[key].get<std::string>();
  if (std::filesystem::path(name).is_absolute()) {
    ThrowBadInput(where + "." + key + ": must be relative to the capture directory, got \"" + name +
                  "\"");
  }
  return name;
}

// The detections with their circle marks corrected for perspective at the solved plate poses
// (views without a pose keep their raw ellipse centres).
std::vector<BoardDetection> Corrected(const std::vector<BoardDetection>& detections,
                                      std::vector<PlateDetection> circles, const CirclePlate& plate,
                                      const CameraModel& camera,
                                      const std::vector<std::optional<Pose>>& camera_from_plate) {
  std::vector<BoardDetection> out = detections;
  for (std::size_t i = 0; i < out.size() && i < circles.size(); ++i) {
    if (!out[i].found || !camera_from_plate[i]) continue;
    CorrectMarkCentres(circles[i], plate, camera, camera_from_plate[i]->WithFrames({}, {}));
    out[i].observation = circles[i].ToObservation();
  }
  return out;
}

std::vector<std::optional<Pose>> ViewPoses(const std::vector<ViewReport>& views,
                                           const std::optional<Pose>& extra = std::nullopt) {
  std::vector<std::optional<Pose>> poses;
  for (const ViewReport& v : views) {
    if (!v.used) {
      poses.emplace_back();
      continue;
    }
    const Pose p = v.camera_from_plate.WithFrames({}, {});
    poses.emplace_back(extra ? extra->WithFrames({}, {}) * p : p);
  }
  return poses;
}

}  // namespace

std::string ToString(CaptureKind kind) {
  switch (kind) {
    case CaptureKind::kHandEye:
      return "handeye";
    case CaptureKind::kMap:
      return "map";
    case CaptureKind::kStereo:
      break;
  }
  return "stereo";
}

CaptureManifest LoadCaptureManifest(const std::filesystem::path& directory) {
  if (!std::filesystem::is_directory(directory)) {
    ThrowBadInput(directory.string() +
                  ": not a directory (expected a capture directory "
                  "with " +
                  kCaptureManifestName + ")");
  }
  const std::filesystem::path file = directory / kCaptureManifestName;
  const std::string where = file.string();
  if (!std::filesystem::exists(file)) {
    ThrowBadInput(where +
                  ": missing; a capture directory needs a manifest listing its "
                  "views (see docs/capture.md)");
  }
  std::ifstream in(file);
  if (!in) throw EnvironmentError(EnvironmentKind::kFileSystem, "cannot read " + where);
  nlohmann::json root;
  try {
    in >> root;
  } catch (const nlohmann::json::parse_error& e) {
    ThrowBadInput(where + ": not valid JSON (" + e.what() + ")");
  }
  if (!root.is_object()) ThrowBadInput(where + ": expected a JSON object");
  static const std::set<std::string> kKnown = {"format", "version", "kind", "source", "views"};
  for (const auto& [key, value] : root.items()) {
    if (kKnown.count(key) == 0) ThrowBadInput(where + ": " + key + ": unknown field");
  }
  if (root.value("format", "") != "waymark-capture") {
    ThrowBadInput(where + ": format: expected \"waymark-capture\"");
  }
  if (!root.contains("version") || !root["version"].is_number_integer()) {
    ThrowBadInput(where + ": version: missing or not an integer");
  }
  const int version = root["version"].get<int>();
  if (version < 1 || version > kCaptureFormatVersion) {
    ThrowBadInput(where + ": version: " + std::to_string(version) +
                  " is not supported (this "
                  "build reads version " +
                  std::to_string(kCaptureFormatVersion) + ")");
  }
  CaptureManifest manifest;
  const std::string kind = root.value("kind", "");
  if (kind == "stereo") {
    manifest.kind = CaptureKind::kStereo;
  } else if (kind == "handeye") {
    manifest.kind = CaptureKind::kHandEye;
  } else if (kind == "map") {
    manifest.kind = CaptureKind::kMap;
  } else {
    ThrowBadInput(where + ": kind: expected \"stereo\", \"handeye\" or \"map\", got \"" + kind +
                  "\"");
  }
  if (root.contains("source")) {
    if (!root["source"].is_string()) ThrowBadInput(where + ": source: expected a string");
    manifest.source = root["source"].get<std::string>();
  }
  if (!root.contains("views") || !root["views"].is_array()) {
    ThrowBadInput(where + ": views: missing or not an array");
  }
  if (root["views"].empty()) {
    ThrowBadInput(where + ": views: empty; the capture holds no image pairs");
  }
  for (std::size_t i = 0; i < root["views"].size(); ++i) {
    const nlohmann::json& v = root["views"][i];
    const std::string at = where + ": views[" + std::to_string(i) + "]";
    if (!v.is_object()) ThrowBadInput(at + ": expected an object");
    const bool map = manifest.kind == CaptureKind::kMap;
    for (const auto& [key, value] : v.items()) {
      const bool known =
          key == "base_from_flange" || (map ? key == "pairs" : (key == "left" || key == "right"));
      if (!known) {
        ThrowBadInput(at + "." + key + ": unknown field" +
                      (map ? " (a map view lists its images in \"pairs\")" : ""));
      }
    }
    CaptureView view;
    if (map) {
      if (!v.contains("pairs") || !v["pairs"].is_array() || v["pairs"].empty()) {
        ThrowBadInput(at +
                      ".pairs: missing or empty (a map view lists its stereo pairs: "
                      "[{\"left\": ..., \"right\": ...}, ...])");
      }
      for (std::size_t k = 0; k < v["pairs"].size(); ++k) {
        const nlohmann::json& p = v["pairs"][k];
        const std::string pair_at = at + ".pairs[" + std::to_string(k) + "]";
        if (!p.is_object()) ThrowBadInput(pair_at + ": expected {\"left\": ..., \"right\": ...}");
        for (const auto& [key, value] : p.items()) {
          if (key != "left" && key != "right")
            ThrowBadInput(pair_at + "." + key + ": unknown field");
        }
        view.pairs.push_back({ReadFileName(p, "left", pair_at), ReadFileName(p, "right", pair_at)});
      }
      view.left = view.pairs.front().left;
      view.right = view.pairs.front().right;
    } else {
      view.left = ReadFileName(v, "left", at);
      view.right = ReadFileName(v, "right", at);
    }
    if (v.contains("base_from_flange")) {
      const nlohmann::json& p = v["base_from_flange"];
      const std::string pose_at = at + ".base_from_flange";
      if (!p.is_object() || !p.contains("xyz_mm") || !p.contains("rotvec_rad") || p.size() != 2) {
        ThrowBadInput(pose_at + ": expected {\"xyz_mm\": [x, y, z], \"rotvec_rad\": [rx, ry, rz]}");
      }
      const Eigen::Vector3d t = ReadVector3(p["xyz_mm"], pose_at + ".xyz_mm");
      const Eigen::Vector3d r = ReadVector3(p["rotvec_rad"], pose_at + ".rotvec_rad");
      view.base_from_flange = Pose::FromTranslationRotationVector(t / 1000.0, r);
    } else if (manifest.kind == CaptureKind::kHandEye) {
      ThrowBadInput(at +
                    ".base_from_flange: missing (a hand-eye capture needs the robot "
                    "pose of every view)");
    }
    manifest.views.push_back(view);
  }
  return manifest;
}

void SaveCaptureManifest(const std::filesystem::path& directory, const CaptureManifest& manifest) {
  nlohmann::json views = nlohmann::json::array();
  for (const CaptureView& v : manifest.views) {
    nlohmann::json view;
    if (manifest.kind == CaptureKind::kMap) {
      std::vector<CapturePair> pairs = v.pairs;
      if (pairs.empty()) pairs.push_back({v.left, v.right});
      nlohmann::json list = nlohmann::json::array();
      for (const CapturePair& p : pairs) list.push_back({{"left", p.left}, {"right", p.right}});
      view["pairs"] = list;
    } else {
      view = {{"left", v.left}, {"right", v.right}};
    }
    if (v.base_from_flange) {
      const Eigen::Vector3d t = v.base_from_flange->translation() * 1000.0;
      const Eigen::Vector3d r = v.base_from_flange->RotationVector();
      view["base_from_flange"] = {{"xyz_mm", {t.x(), t.y(), t.z()}},
                                  {"rotvec_rad", {r.x(), r.y(), r.z()}}};
    }
    views.push_back(view);
  }
  const nlohmann::json root = {{"format", "waymark-capture"},
                               {"version", kCaptureFormatVersion},
                               {"kind", ToString(manifest.kind)},
                               {"source", manifest.source},
                               {"views", views}};
  const std::filesystem::path file = directory / kCaptureManifestName;
  std::ofstream out(file);
  out << root.dump(2) << "\n";
  if (!out) throw EnvironmentError(EnvironmentKind::kFileSystem, "cannot write " + file.string());
}

ImageFileSize CheckCaptureImageSizes(const std::filesystem::path& directory,
                                     const CaptureManifest& manifest, CaptureCameras cameras) {
  ImageFileSize first;
  std::string first_file;
  const auto check = [&](const std::string& name) {
    const std::filesystem::path file = directory / name;
    const ImageFileSize size = ReadImageFileSize(file);
    if (first_file.empty()) {
      first = size;
      first_file = file.string();
    } else if (size.width != first.width || size.height != first.height) {
      ThrowBadInput(file.string() + ": image is " + Size(size.width, size.height) + ", but " +
                    first_file + " is " + Size(first.width, first.height) +
                    "; every image of a capture must have the same size");
    }
  };
  for (const CaptureView& view : manifest.views) {
    if (cameras != CaptureCameras::kRight) check(view.left);
    if (cameras != CaptureCameras::kLeft) check(view.right);
    for (std::size_t k = 1; k < view.pairs.size(); ++k) {
      if (cameras != CaptureCameras::kRight) check(view.pairs[k].left);
      if (cameras != CaptureCameras::kLeft) check(view.pairs[k].right);
    }
  }
  return first;
}

BoardDetection DetectCaptureImage(const Image8& image, const PlateDescription& plate,
                                  const CaptureDetectionOptions& options, PlateDetection* circle,
                                  PlateDetector* boards) {
  if (plate.kind != PlateKind::kCircleMarks) {
    if (boards) return boards->Detect(image);
    return DetectPlate(image, plate, options.board, options.circle);
  }
  PlateDetection local;
  PlateDetection& c = circle ? *circle : local;
  c = DetectCirclePlate(image, plate.circle, options.circle);
  BoardDetection detection;
  detection.found = c.found;
  detection.message = c.message;
  detection.rejected = c.rejected;
  if (c.found) detection.observation = c.ToObservation();
  return detection;
}

CaptureDetections DetectCapture(const std::filesystem::path& directory,
                                const CaptureManifest& manifest, const PlateDescription& plate,
                                CaptureCameras cameras, const CaptureDetectionOptions& options,
                                const CancellationToken& cancel, ProgressSink& progress) {
  CaptureDetections out;
  const std::size_t n = manifest.views.size();
  out.left.resize(n);
  out.right.resize(n);
  if (plate.kind == PlateKind::kCircleMarks) {
    out.left_circle.resize(n);
    out.right_circle.resize(n);
  }
  const ImageFileSize size = CheckCaptureImageSizes(directory, manifest, cameras);
  out.width = size.width;
  out.height = size.height;
  // One detector per camera: a same-parity chessboard follows each camera's previous view.
  PlateDetector left_boards(plate, options.board, options.circle);
  PlateDetector right_boards(plate, options.board, options.circle);
  const auto detect = [&](const std::string& name, BoardDetection& detection,
                          PlateDetection* circle, PlateDetector& boards) {
    const std::filesystem::path file = directory / name;
    const Image8 image = LoadGreyImage(file);
    if (image.width != out.width || image.height != out.height) {  // header and pixels disagree
      ThrowBadInput(file.string() + ": image is " + Size(image.width, image.height) +
                    " but its header says " + Size(out.width, out.height));
    }
    detection = DetectCaptureImage(image, plate, options, circle, &boards);
  };
  for (std::size_t i = 0; i < n; ++i) {
    cancel.ThrowIfCancelled();
    progress.Report(
        static_cast<double>(i) / n,
        "detecting the plate in view " + std::to_string(i + 1) + " of " + std::to_string(n));
    const bool circle = plate.kind == PlateKind::kCircleMarks;
    if (cameras != CaptureCameras::kRight) {
      detect(manifest.views[i].left, out.left[i], circle ? &out.left_circle[i] : nullptr,
             left_boards);
    }
    if (cameras != CaptureCameras::kLeft) {
      detect(manifest.views[i].right, out.right[i], circle ? &out.right_circle[i] : nullptr,
             right_boards);
    }
  }
  progress.Report(1.0, "detection done");
  return out;
}

std::vector<PlateObservation> Observations(const std::vector<BoardDetection>& detections) {
  std::vector<PlateObservation> obs;
  for (const BoardDetection& d : detections)
    obs.push_back(d.found ? d.observation : PlateObservation{});
  return obs;
}

MonoCalibrationResult CalibrateMonoCapture(const CaptureDetections& detections,
                                           const PlateDescription& plate, bool left_camera,
                                           const CaptureCalibrationOptions& options,
                                           const CancellationToken& cancel,
                                           ProgressSink& progress) {
  const auto& views = left_camera ? detections.left : detections.right;
  const auto points = plate.Points();
  SubProgress first(progress, 0.0, 0.5);
  MonoCalibrationResult result =
      CalibrateMono(detections.width, detections.height, points, Observations(views),
                    options.calibration, cancel, first);
  if (plate.kind == PlateKind::kCircleMarks && options.correct_perspective && result.IsUsable()) {
    const auto& circles = left_camera ? detections.left_circle : detections.right_circle;
    const auto corrected =
        Corrected(views, circles, plate.circle, result.camera, ViewPoses(result.views));
    SubProgress second(progress, 0.5, 1.0);
    MonoCalibrationResult again =
        CalibrateMono(detections.width, detections.height, points, Observations(corrected),
                      options.calibration, cancel, second);
    if (again.IsUsable()) result = std::move(again);
  }
  return result;
}

StereoCalibrationResult CalibrateStereoCapture(const CaptureDetections& detections,
                                               const PlateDescription& plate,
                                               const CaptureCalibrationOptions& options,
                                               const CancellationToken& cancel,
                                               ProgressSink& progress) {
  const auto points = plate.Points();
  SubProgress first(progress, 0.0, 0.5);
  StereoCalibrationResult result =
      CalibrateStereo(detections.width, detections.height, points, Observations(detections.left),
                      Observations(detections.right), options.calibration, cancel, first);
  if (plate.kind == PlateKind::kCircleMarks && options.correct_perspective && result.IsUsable()) {
    const StereoRig& rig = *result.rig;
    const auto left = Corrected(detections.left, detections.left_circle, plate.circle, rig.left(),
                                ViewPoses(result.left_views));
    const auto right = Corrected(detections.right, detections.right_circle, plate.circle,
                                 rig.right(), ViewPoses(result.left_views, rig.right_from_left()));
    SubProgress second(progress, 0.5, 1.0);
    StereoCalibrationResult again =
        CalibrateStereo(detections.width, detections.height, points, Observations(left),
                        Observations(right), options.calibration, cancel, second);
    if (again.IsUsable()) result = std::move(again);
  }
  return result;
}

HandEyeResult CalibrateHandEyeCapture(const CaptureDetections& detections,
                                      const CaptureManifest& manifest,
                                      const PlateDescription& plate, const StereoRig& rig,
                                      bool correct_perspective, const HandEyeOptions& options,
                                      const CancellationToken& cancel, ProgressSink& progress) {
  const auto points = plate.Points();
  std::vector<HandEyePose> poses;
  for (std::size_t i = 0; i < manifest.views.size(); ++i) {
    Require(manifest.views[i].base_from_flange.has_value(),
            "hand-eye capture view without a robot pose");
    HandEyePose pose;
    pose.base_from_flange = *manifest.views[i].base_from_flange;
    if (detections.left[i].found && detections.right[i].found) {
      pose.left = detections.left[i].observation;
      pose.right = detections.right[i].observation;
      if (plate.kind == PlateKind::kCircleMarks && correct_perspective) {
        PlateDetection l = detections.left_circle[i];
        PlateDetection r = detections.right_circle[i];
        if (CorrectStereoMarkCentres(rig, plate.circle, l, r)) {
          pose.left = l.ToObservation();
          pose.right = r.ToObservation();
        }
      }
    }
    poses.push_back(pose);
  }
  return CalibrateHandEye(rig, points, poses, options, cancel, progress);
}

}  // namespace waymark::calibration

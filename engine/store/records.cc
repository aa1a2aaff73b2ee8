// SPDX-License-Identifier: GPL-3.0-or-later
// Names, times and validation of the store's records.
#include "engine/store/records.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <ctime>

#include "engine/core/errors.h"
#include "engine/core/validation.h"
#include "engine/store/content_hash.h"

namespace waymark::store {
namespace {

// Record-specific checks beside the numeric ones of ProblemCollector (engine/core/validation.h);
// each adds "field ...: rule" to `problems`.
using Problems = std::vector<std::string>;

void NotEmpty(Problems& problems, const std::string& field, const std::string& value) {
  if (value.empty()) problems.push_back(field + " is empty: it is required");
}

void NonNegativeFinite(Problems& problems, const std::string& field, double value) {
  ProblemCollector{problems}(std::isfinite(value) && value >= 0.0, field, value,
                             "must be finite and >= 0");
}

void Positive(Problems& problems, const std::string& field, double value) {
  ProblemCollector{problems}(std::isfinite(value) && value > 0.0, field, value,
                             "must be finite and > 0");
}

void NonNegative(Problems& problems, const std::string& field, int value) {
  ProblemCollector{problems}(value >= 0, field, value, "must be >= 0");
}

void ImageRef(Problems& problems, const std::string& field, const ImageHash& hash) {
  if (!hash.empty() && !IsContentHash(hash)) {
    problems.push_back(field + " = '" + hash +
                       "': must be empty or a SHA-256 of 64 lowercase hex digits");
  }
}

template <typename Tag>
void ValidId(Problems& problems, const std::string& field, Id<Tag> id) {
  if (!id.IsValid()) problems.push_back(field + " is not set: a stored id is required");
}

void Reason(Problems& problems, const std::string& field, bool accepted,
            const std::string& reason) {
  if (!accepted && reason.empty()) {
    problems.push_back(field + " is empty: a rejected item needs the reason it was rejected");
  }
  if (accepted && !reason.empty()) {
    problems.push_back(field + " = '" + reason + "': an accepted item has no rejection reason");
  }
}

void Frames(Problems& problems, const std::string& field, const Pose& pose, FrameKind target,
            FrameKind source) {
  if (pose.target().IsSpecified() && pose.target().kind != target) {
    problems.push_back(field + " has target frame " + waymark::ToString(pose.target()) +
                       ": expected " + waymark::ToString(Frame{target, 0}) + " (or unspecified)");
  }
  if (pose.source().IsSpecified() && pose.source().kind != source) {
    problems.push_back(field + " has source frame " + waymark::ToString(pose.source()) +
                       ": expected " + waymark::ToString(Frame{source, 0}) + " (or unspecified)");
  }
}

// Every item of `items` whose key (`key_of(item)`, an integer) repeats an earlier item's:
// "<list>[3].<key_name> = 2: repeats <list_name>[1]". `list` is the field path of the list
// ("stereo_calibration.views"), `list_name` its last part ("views").
template <typename Item, typename KeyOf>
void NoRepeatedKeys(Problems& problems, const std::string& list, const std::string& list_name,
                    const std::vector<Item>& items, const std::string& key_name, KeyOf key_of) {
  for (std::size_t i = 0; i < items.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (key_of(items[j]) == key_of(items[i])) {
        problems.push_back(list + "[" + std::to_string(i) + "]." + key_name + " = " +
                           std::to_string(key_of(items[i])) + ": repeats " + list_name + "[" +
                           std::to_string(j) + "]");
        break;
      }
    }
  }
}

void ValidateCamera(Problems& problems, const std::string& field, const CameraParameters& camera) {
  if (camera.width_px <= 0 || camera.height_px <= 0) {
    problems.push_back(field + " size " + std::to_string(camera.width_px) + "x" +
                       std::to_string(camera.height_px) + " px: width and height must be > 0");
  }
  for (std::size_t i = 0; i < camera.camera_matrix.size(); ++i) {
    if (!std::isfinite(camera.camera_matrix[i])) {
      problems.push_back(field + ".camera_matrix[" + std::to_string(i) + "] is not finite");
    }
  }
  ProblemCollector{problems}(camera.camera_matrix[8] == 1.0, field + ".camera_matrix[8]",
                             camera.camera_matrix[8], "K's bottom-right entry must be 1");
  for (std::size_t i = 0; i < camera.distortion.size(); ++i) {
    if (!std::isfinite(camera.distortion[i])) {
      problems.push_back(field + ".distortion[" + std::to_string(i) + "] is not finite");
    }
  }
}

}  // namespace

TimePoint NowUtc() {
  return std::chrono::time_point_cast<std::chrono::microseconds>(std::chrono::system_clock::now());
}

std::string FormatUtc(TimePoint time) {
  const auto since_epoch = time.time_since_epoch().count();
  std::int64_t seconds = since_epoch / 1000000;
  std::int64_t micros = since_epoch % 1000000;
  if (micros < 0) {
    micros += 1000000;
    seconds -= 1;
  }
  const std::time_t t = static_cast<std::time_t>(seconds);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%04d-%02d-%02dT%02d:%02d:%02d.%06dZ", tm.tm_year + 1900,
                tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec,
                static_cast<int>(micros));
  return buffer;
}

TimePoint ParseUtc(std::string_view text) {
  int year = 0, month = 0, day = 0, hour = 0, minute = 0, second = 0, micros = 0;
  char z = 0;
  const std::string copy(text);
  if (copy.size() != 27 ||
      std::sscanf(copy.c_str(), "%4d-%2d-%2dT%2d:%2d:%2d.%6d%c", &year, &month, &day, &hour,
                  &minute, &second, &micros, &z) != 8 ||
      z != 'Z' || month < 1 || month > 12 || day < 1 || day > 31 || hour > 23 || minute > 59 ||
      second > 60) {
    ThrowInvalidArgument("time '" + copy +
                         "' is not ISO-8601 UTC like 2026-12-13T08:07:01.123456Z");
  }
  std::tm tm{};
  tm.tm_year = year - 1900;
  tm.tm_mon = month - 1;
  tm.tm_mday = day;
  tm.tm_hour = hour;
  tm.tm_min = minute;
  tm.tm_sec = second;
  const std::int64_t seconds = timegm(&tm);
  return TimePoint(std::chrono::microseconds(seconds * 1000000 + micros));
}

std::string_view ToString(LengthUnit unit) { return unit == LengthUnit::kMetre ? "m" : "mm"; }
std::string_view ToString(MapKind kind) { return kind == MapKind::kMarkerToMarker ? "M2M" : "M2O"; }
std::string_view ToString(MapStatus status) {
  return status == MapStatus::kArchived ? "archived" : "active";
}
std::string_view ToString(RelationMethod method) {
  return method == RelationMethod::kJoint ? "joint" : "view-mean";
}
std::optional<RelationMethod> ParseRelationMethod(std::string_view text) {
  if (text == "view-mean") return RelationMethod::kViewMean;
  if (text == "joint") return RelationMethod::kJoint;
  return std::nullopt;
}
std::string_view ToString(JobStatus status) {
  switch (status) {
    case JobStatus::kRunning:
      return "running";
    case JobStatus::kSucceeded:
      return "succeeded";
    case JobStatus::kFailed:
      return "failed";
    case JobStatus::kCancelled:
      return "cancelled";
  }
  return "running";
}

std::vector<std::string> Validate(const WorkstationRecord& record) {
  Problems p;
  NotEmpty(p, "workstation.name", record.name);
  return p;
}

std::vector<std::string> Validate(const CadModelRecord& record) {
  Problems p;
  if (!IsContentHash(record.content_hash)) {
    p.push_back("cad_model.content_hash = '" + record.content_hash +
                "': must be a SHA-256 of 64 lowercase hex digits");
  }
  NotEmpty(p, "cad_model.file_name", record.file_name);
  NotEmpty(p, "cad_model.name", record.name);
  return p;
}

std::vector<std::string> Validate(const MarkerRecord& record) {
  Problems p;
  NotEmpty(p, "marker.type", record.type);
  Positive(p, "marker.size_mm", record.size_mm);
  return p;
}

std::vector<std::string> Validate(const RobotRecord& record) {
  Problems p;
  NotEmpty(p, "robot.serial", record.serial);
  return p;
}

std::vector<std::string> Validate(const CameraRigRecord& record) {
  Problems p;
  NotEmpty(p, "camera_rig.serial", record.serial);
  return p;
}

std::vector<std::string> Validate(const StereoCalibrationRecord& record) {
  Problems p;
  ValidId(p, "stereo_calibration.rig", record.rig);
  ValidateCamera(p, "stereo_calibration.left", record.left);
  ValidateCamera(p, "stereo_calibration.right", record.right);
  Frames(p, "stereo_calibration.right_from_left", record.right_from_left, FrameKind::kRightCamera,
         FrameKind::kCamera);
  NonNegativeFinite(p, "stereo_calibration.rms_px", record.rms_px);
  NonNegativeFinite(p, "stereo_calibration.epipolar_rms_px", record.epipolar_rms_px);
  for (std::size_t i = 0; i < record.views.size(); ++i) {
    const auto& view = record.views[i];
    const std::string f = "stereo_calibration.views[" + std::to_string(i) + "]";
    ImageRef(p, f + ".left_image", view.left_image);
    ImageRef(p, f + ".right_image", view.right_image);
    NonNegativeFinite(p, f + ".rms_px", view.rms_px);
    Reason(p, f + ".rejection_reason", view.accepted, view.rejection_reason);
  }
  NoRepeatedKeys(p, "stereo_calibration.views", "views", record.views, "view_index",
                 [](const auto& v) { return v.view_index; });
  return p;
}

std::vector<std::string> Validate(const HandEyeCalibrationRecord& record) {
  Problems p;
  ValidId(p, "hand_eye.robot", record.robot);
  ValidId(p, "hand_eye.rig", record.rig);
  Frames(p, "hand_eye.flange_from_camera", record.flange_from_camera, FrameKind::kFlange,
         FrameKind::kCamera);
  NotEmpty(p, "hand_eye.method", record.method);
  NonNegativeFinite(p, "hand_eye.translation_rms_mm", record.translation_rms_mm);
  NonNegativeFinite(p, "hand_eye.rotation_rms_deg", record.rotation_rms_deg);
  for (std::size_t i = 0; i < record.views.size(); ++i) {
    const auto& view = record.views[i];
    const std::string f = "hand_eye.views[" + std::to_string(i) + "]";
    Frames(p, f + ".base_from_flange", view.base_from_flange, FrameKind::kBase, FrameKind::kFlange);
    Frames(p, f + ".camera_from_plate", view.camera_from_plate, FrameKind::kCamera,
           FrameKind::kPlate);
    ImageRef(p, f + ".image", view.image);
    Reason(p, f + ".rejection_reason", view.accepted, view.rejection_reason);
  }
  NoRepeatedKeys(p, "hand_eye.views", "views", record.views, "view_index",
                 [](const auto& v) { return v.view_index; });
  return p;
}

std::vector<std::string> Validate(const MapRecord& record) {
  Problems p;
  ValidId(p, "map.workstation", record.workstation);
  NotEmpty(p, "map.name", record.name);
  if (record.kind == MapKind::kMarkerToObject && !record.object_model.IsValid()) {
    p.push_back("map.object_model is not set: an M2O map needs the CAD model of its object");
  }
  if (record.kind == MapKind::kMarkerToMarker && record.object_model.IsValid()) {
    p.push_back("map.object_model = " + std::to_string(record.object_model.value()) +
                ": an M2M map has no object model");
  }
  const MapQuality& q = record.quality;
  NonNegative(p, "map.quality.view_count", q.view_count);
  if (q.accepted_view_count < 0 || q.accepted_view_count > q.view_count) {
    p.push_back("map.quality.accepted_view_count = " + std::to_string(q.accepted_view_count) +
                ": must be between 0 and view_count (" + std::to_string(q.view_count) + ")");
  }
  NonNegativeFinite(p, "map.quality.rms_translation_mm", q.rms_translation_mm);
  NonNegativeFinite(p, "map.quality.rms_rotation_deg", q.rms_rotation_deg);
  NonNegativeFinite(p, "map.quality.max_spread_translation_mm", q.max_spread_translation_mm);
  NonNegativeFinite(p, "map.quality.max_spread_rotation_deg", q.max_spread_rotation_deg);
  if (record.kind == MapKind::kMarkerToObject) {
    if (record.reference_marker.IsValid()) {
      p.push_back("map.reference_marker = " + std::to_string(record.reference_marker.value()) +
                  ": only an M2M map has a reference marker");
    }
    if (!record.virtual_frame_markers.empty()) {
      p.push_back("map.virtual_frame_markers has " +
                  std::to_string(record.virtual_frame_markers.size()) +
                  " marker(s): only an M2M map has a virtual frame");
    }
  } else if (record.reference_marker.IsValid() && !record.virtual_frame_markers.empty()) {
    p.push_back(
        "map.virtual_frame_markers: an M2M map has a reference marker or a virtual frame, not "
        "both");
  }
  for (std::size_t i = 0; i < record.virtual_frame_markers.size(); ++i) {
    ValidId(p, "map.virtual_frame_markers[" + std::to_string(i) + "]",
            record.virtual_frame_markers[i]);
  }
  for (std::size_t i = 0; i < record.markers.size(); ++i) {
    const auto& marker = record.markers[i];
    const std::string f = "map.markers[" + std::to_string(i) + "]";
    ValidId(p, f + ".marker", marker.marker);
    // M2M: the "object" is the reference marker's frame or the virtual frame standing for it.
    if (record.kind == MapKind::kMarkerToObject) {
      Frames(p, f + ".marker_from_object", marker.marker_from_object, FrameKind::kMarker,
             FrameKind::kObject);
    } else if (marker.marker_from_object.source().kind != FrameKind::kObject) {
      Frames(p, f + ".marker_from_object", marker.marker_from_object, FrameKind::kMarker,
             FrameKind::kMarker);
    }
    NonNegativeFinite(p, f + ".spread_translation_mm", marker.spread_translation_mm);
    NonNegativeFinite(p, f + ".spread_rotation_deg", marker.spread_rotation_deg);
    NonNegative(p, f + ".observation_count", marker.observation_count);
    NonNegative(p, f + ".view_count", marker.view_count);
    NonNegativeFinite(p, f + ".max_translation_mm", marker.max_translation_mm);
    NonNegativeFinite(p, f + ".max_rotation_deg", marker.max_rotation_deg);
    if (marker.covariance) {
      const Covariance6& c = *marker.covariance;
      bool finite = true, symmetric = true;
      for (int r = 0; r < 6; ++r) {
        for (int k = 0; k < 6; ++k) {
          finite = finite && std::isfinite(c[6 * r + k]);
          // Symmetric up to rounding of the solver that made it.
          const double scale = std::sqrt(std::abs(c[7 * r]) * std::abs(c[7 * k]));
          symmetric = symmetric && std::abs(c[6 * r + k] - c[6 * k + r]) <= 1e-9 * scale;
        }
      }
      if (!finite) p.push_back(f + ".covariance has a value that is not finite");
      if (finite && !symmetric) p.push_back(f + ".covariance is not symmetric");
      for (int r = 0; r < 6; ++r) {
        if (finite && c[7 * r] < 0.0) {
          p.push_back(f + ".covariance[" + std::to_string(7 * r) +
                      "] = " + std::to_string(c[7 * r]) + ": a variance must be >= 0");
        }
      }
    }
  }
  // One relation per marker and method.
  for (std::size_t i = 0; i < record.markers.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (record.markers[j].marker == record.markers[i].marker &&
          record.markers[j].method == record.markers[i].method) {
        p.push_back("map.markers[" + std::to_string(i) +
                    "].marker = " + std::to_string(record.markers[i].marker.value()) +
                    ": repeats markers[" + std::to_string(j) + "] with the same method (" +
                    std::string(ToString(record.markers[i].method)) + ")");
        break;
      }
    }
  }
  for (std::size_t i = 0; i < record.observations.size(); ++i) {
    const auto& observation = record.observations[i];
    const std::string f = "map.observations[" + std::to_string(i) + "]";
    NonNegative(p, f + ".view_index", observation.view_index);
    NonNegative(p, f + ".grab_index", observation.grab_index);
    Frames(p, f + ".camera_from_target", observation.camera_from_target, FrameKind::kCamera,
           observation.marker.IsValid() ? FrameKind::kMarker : FrameKind::kObject);
    Reason(p, f + ".rejection_reason", observation.accepted, observation.rejection_reason);
    ImageRef(p, f + ".image", observation.image);
    ImageRef(p, f + ".right_image", observation.right_image);
    for (const char c : observation.rejection_rule) {
      if (!(std::islower(static_cast<unsigned char>(c)) ||
            std::isdigit(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == ',' ||
            c == '-')) {
        p.push_back(f + ".rejection_rule = '" + observation.rejection_rule +
                    "': rule ids are lowercase letters, digits and _ . - (comma-separated)");
        break;
      }
    }
  }
  return p;
}

std::vector<std::string> Validate(const JobRecord& record) {
  Problems p;
  ValidId(p, "job.workstation", record.workstation);
  NotEmpty(p, "job.kind", record.kind);
  return p;
}

std::vector<std::string> Validate(const JobStepRecord& record) {
  Problems p;
  NonNegative(p, "job_step.step_index", record.step_index);
  NonNegative(p, "job_step.support_point", record.support_point);
  Frames(p, "job_step.base_from_object_detected", record.base_from_object_detected,
         FrameKind::kBase, FrameKind::kObject);
  Frames(p, "job_step.base_from_flange_commanded", record.base_from_flange_commanded,
         FrameKind::kBase, FrameKind::kFlange);
  NonNegativeFinite(p, "job_step.detection_ms", record.detection_ms);
  NonNegativeFinite(p, "job_step.motion_ms", record.motion_ms);
  return p;
}

}  // namespace waymark::store

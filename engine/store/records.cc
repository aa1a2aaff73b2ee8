// SPDX-License-Identifier: GPL-3.0-or-later
// Names, times and validation of the store's records.
#include "engine/store/records.h"

#include <cmath>
#include <cstdio>
#include <ctime>

#include "engine/core/errors.h"
#include "engine/store/content_hash.h"

namespace waymark::store {
namespace {

class Problems {
 public:
  void Add(std::string problem) { problems_.push_back(std::move(problem)); }
  void NotEmpty(const std::string& field, const std::string& value) {
    if (value.empty()) Add(field + " is empty: it is required");
  }
  void NonNegativeFinite(const std::string& field, double value) {
    if (!std::isfinite(value) || value < 0.0) {
      Add(field + " = " + std::to_string(value) + ": must be finite and >= 0");
    }
  }
  void Positive(const std::string& field, double value) {
    if (!std::isfinite(value) || value <= 0.0) {
      Add(field + " = " + std::to_string(value) + ": must be finite and > 0");
    }
  }
  void ImageRef(const std::string& field, const ImageHash& hash) {
    if (!hash.empty() && !IsContentHash(hash)) {
      Add(field + " = '" + hash + "': must be empty or a SHA-256 of 64 lowercase hex digits");
    }
  }
  template <typename Tag>
  void ValidId(const std::string& field, Id<Tag> id) {
    if (!id.IsValid()) Add(field + " is not set: a stored id is required");
  }
  void Reason(const std::string& field, bool accepted, const std::string& reason) {
    if (!accepted && reason.empty()) {
      Add(field + " is empty: a rejected item needs the reason it was rejected");
    }
    if (accepted && !reason.empty()) {
      Add(field + " = '" + reason + "': an accepted item has no rejection reason");
    }
  }
  void Frames(const std::string& field, const Pose& pose, FrameKind target, FrameKind source) {
    if (pose.target().IsSpecified() && pose.target().kind != target) {
      Add(field + " has target frame " + waymark::ToString(pose.target()) + ": expected " +
          waymark::ToString(Frame{target, 0}) + " (or unspecified)");
    }
    if (pose.source().IsSpecified() && pose.source().kind != source) {
      Add(field + " has source frame " + waymark::ToString(pose.source()) + ": expected " +
          waymark::ToString(Frame{source, 0}) + " (or unspecified)");
    }
  }
  std::vector<std::string> Take() { return std::move(problems_); }

 private:
  std::vector<std::string> problems_;
};

void ValidateCamera(Problems& problems, const std::string& field, const CameraParameters& camera) {
  if (camera.width_px <= 0 || camera.height_px <= 0) {
    problems.Add(field + " size " + std::to_string(camera.width_px) + "x" +
                 std::to_string(camera.height_px) + " px: width and height must be > 0");
  }
  for (std::size_t i = 0; i < camera.camera_matrix.size(); ++i) {
    if (!std::isfinite(camera.camera_matrix[i])) {
      problems.Add(field + ".camera_matrix[" + std::to_string(i) + "] is not finite");
    }
  }
  if (camera.camera_matrix[8] != 1.0) {
    problems.Add(field + ".camera_matrix[8] = " + std::to_string(camera.camera_matrix[8]) +
                 ": K's bottom-right entry must be 1");
  }
  for (std::size_t i = 0; i < camera.distortion.size(); ++i) {
    if (!std::isfinite(camera.distortion[i])) {
      problems.Add(field + ".distortion[" + std::to_string(i) + "] is not finite");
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
  p.NotEmpty("workstation.name", record.name);
  return p.Take();
}

std::vector<std::string> Validate(const CadModelRecord& record) {
  Problems p;
  if (!IsContentHash(record.content_hash)) {
    p.Add("cad_model.content_hash = '" + record.content_hash +
          "': must be a SHA-256 of 64 lowercase hex digits");
  }
  p.NotEmpty("cad_model.file_name", record.file_name);
  p.NotEmpty("cad_model.name", record.name);
  return p.Take();
}

std::vector<std::string> Validate(const MarkerRecord& record) {
  Problems p;
  p.NotEmpty("marker.type", record.type);
  p.Positive("marker.size_mm", record.size_mm);
  return p.Take();
}

std::vector<std::string> Validate(const RobotRecord& record) {
  Problems p;
  p.NotEmpty("robot.serial", record.serial);
  return p.Take();
}

std::vector<std::string> Validate(const CameraRigRecord& record) {
  Problems p;
  p.NotEmpty("camera_rig.serial", record.serial);
  return p.Take();
}

std::vector<std::string> Validate(const StereoCalibrationRecord& record) {
  Problems p;
  p.ValidId("stereo_calibration.rig", record.rig);
  ValidateCamera(p, "stereo_calibration.left", record.left);
  ValidateCamera(p, "stereo_calibration.right", record.right);
  p.Frames("stereo_calibration.right_from_left", record.right_from_left, FrameKind::kRightCamera,
           FrameKind::kCamera);
  p.NonNegativeFinite("stereo_calibration.rms_px", record.rms_px);
  p.NonNegativeFinite("stereo_calibration.epipolar_rms_px", record.epipolar_rms_px);
  for (std::size_t i = 0; i < record.views.size(); ++i) {
    const auto& view = record.views[i];
    const std::string f = "stereo_calibration.views[" + std::to_string(i) + "]";
    p.ImageRef(f + ".left_image", view.left_image);
    p.ImageRef(f + ".right_image", view.right_image);
    p.NonNegativeFinite(f + ".rms_px", view.rms_px);
    p.Reason(f + ".rejection_reason", view.accepted, view.rejection_reason);
    for (std::size_t j = 0; j < i; ++j) {
      if (record.views[j].view_index == view.view_index) {
        p.Add(f + ".view_index = " + std::to_string(view.view_index) + ": repeats views[" +
              std::to_string(j) + "]");
      }
    }
  }
  return p.Take();
}

std::vector<std::string> Validate(const HandEyeCalibrationRecord& record) {
  Problems p;
  p.ValidId("hand_eye.robot", record.robot);
  p.ValidId("hand_eye.rig", record.rig);
  p.Frames("hand_eye.flange_from_camera", record.flange_from_camera, FrameKind::kFlange,
           FrameKind::kCamera);
  p.NotEmpty("hand_eye.method", record.method);
  p.NonNegativeFinite("hand_eye.translation_rms_mm", record.translation_rms_mm);
  p.NonNegativeFinite("hand_eye.rotation_rms_deg", record.rotation_rms_deg);
  for (std::size_t i = 0; i < record.views.size(); ++i) {
    const auto& view = record.views[i];
    const std::string f = "hand_eye.views[" + std::to_string(i) + "]";
    p.Frames(f + ".base_from_flange", view.base_from_flange, FrameKind::kBase, FrameKind::kFlange);
    p.Frames(f + ".camera_from_plate", view.camera_from_plate, FrameKind::kCamera,
             FrameKind::kPlate);
    p.ImageRef(f + ".image", view.image);
    p.Reason(f + ".rejection_reason", view.accepted, view.rejection_reason);
    for (std::size_t j = 0; j < i; ++j) {
      if (record.views[j].view_index == view.view_index) {
        p.Add(f + ".view_index = " + std::to_string(view.view_index) + ": repeats views[" +
              std::to_string(j) + "]");
      }
    }
  }
  return p.Take();
}

std::vector<std::string> Validate(const MapRecord& record) {
  Problems p;
  p.ValidId("map.workstation", record.workstation);
  p.NotEmpty("map.name", record.name);
  if (record.kind == MapKind::kMarkerToObject && !record.object_model.IsValid()) {
    p.Add("map.object_model is not set: an M2O map needs the CAD model of its object");
  }
  if (record.kind == MapKind::kMarkerToMarker && record.object_model.IsValid()) {
    p.Add("map.object_model = " + std::to_string(record.object_model.value()) +
          ": an M2M map has no object model");
  }
  const MapQuality& q = record.quality;
  if (q.view_count < 0)
    p.Add("map.quality.view_count = " + std::to_string(q.view_count) + ": must be >= 0");
  if (q.accepted_view_count < 0 || q.accepted_view_count > q.view_count) {
    p.Add("map.quality.accepted_view_count = " + std::to_string(q.accepted_view_count) +
          ": must be between 0 and view_count (" + std::to_string(q.view_count) + ")");
  }
  p.NonNegativeFinite("map.quality.rms_translation_mm", q.rms_translation_mm);
  p.NonNegativeFinite("map.quality.rms_rotation_deg", q.rms_rotation_deg);
  p.NonNegativeFinite("map.quality.max_spread_translation_mm", q.max_spread_translation_mm);
  p.NonNegativeFinite("map.quality.max_spread_rotation_deg", q.max_spread_rotation_deg);
  for (std::size_t i = 0; i < record.markers.size(); ++i) {
    const auto& marker = record.markers[i];
    const std::string f = "map.markers[" + std::to_string(i) + "]";
    p.ValidId(f + ".marker", marker.marker);
    p.Frames(f + ".marker_from_object", marker.marker_from_object, FrameKind::kMarker,
             record.kind == MapKind::kMarkerToObject ? FrameKind::kObject : FrameKind::kMarker);
    p.NonNegativeFinite(f + ".spread_translation_mm", marker.spread_translation_mm);
    p.NonNegativeFinite(f + ".spread_rotation_deg", marker.spread_rotation_deg);
    if (marker.observation_count < 0) p.Add(f + ".observation_count must be >= 0");
    for (std::size_t j = 0; j < i; ++j) {
      if (record.markers[j].marker == marker.marker) {
        p.Add(f + ".marker = " + std::to_string(marker.marker.value()) + ": repeats markers[" +
              std::to_string(j) + "]");
      }
    }
  }
  for (std::size_t i = 0; i < record.observations.size(); ++i) {
    const auto& observation = record.observations[i];
    const std::string f = "map.observations[" + std::to_string(i) + "]";
    if (observation.view_index < 0) {
      p.Add(f + ".view_index = " + std::to_string(observation.view_index) + ": must be >= 0");
    }
    p.Frames(f + ".camera_from_target", observation.camera_from_target, FrameKind::kCamera,
             observation.marker.IsValid() ? FrameKind::kMarker : FrameKind::kObject);
    p.Reason(f + ".rejection_reason", observation.accepted, observation.rejection_reason);
    p.ImageRef(f + ".image", observation.image);
  }
  return p.Take();
}

std::vector<std::string> Validate(const JobRecord& record) {
  Problems p;
  p.ValidId("job.workstation", record.workstation);
  p.NotEmpty("job.kind", record.kind);
  return p.Take();
}

std::vector<std::string> Validate(const JobStepRecord& record) {
  Problems p;
  if (record.step_index < 0)
    p.Add("job_step.step_index = " + std::to_string(record.step_index) + ": must be >= 0");
  if (record.support_point < 0) {
    p.Add("job_step.support_point = " + std::to_string(record.support_point) + ": must be >= 0");
  }
  p.Frames("job_step.base_from_object_detected", record.base_from_object_detected, FrameKind::kBase,
           FrameKind::kObject);
  p.Frames("job_step.base_from_flange_commanded", record.base_from_flange_commanded,
           FrameKind::kBase, FrameKind::kFlange);
  p.NonNegativeFinite("job_step.detection_ms", record.detection_ms);
  p.NonNegativeFinite("job_step.motion_ms", record.motion_ms);
  return p.Take();
}

}  // namespace waymark::store

// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The records the store keeps, in domain terms: workstations, CAD models, markers, robots,
// camera rigs, stereo and hand-eye calibrations (full history), marker maps with every
// observation behind them, and jobs with per-support-point logs. Plain values: the modules that
// produce them (calibration, mapping, servoing) convert their results into these records.
//
// Units: poses in metres (geometry::Pose, named target_from_source); reported metrics carry
// their unit in the name (rms_px, spread_translation_mm, rotation_rms_deg). Times are UTC.

#include <array>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/core/id.h"
#include "engine/geometry/pose.h"

namespace waymark::store {

using WorkstationId = Id<struct WorkstationTag>;
using CadModelId = Id<struct CadModelTag>;
using MarkerId = Id<struct MarkerTag>;
using RobotId = Id<struct RobotTag>;
using CameraRigId = Id<struct CameraRigTag>;
using StereoCalibrationId = Id<struct StereoCalibrationTag>;
using HandEyeCalibrationId = Id<struct HandEyeCalibrationTag>;
using MapId = Id<struct MapTag>;
using JobId = Id<struct JobTag>;

// Wall-clock time, stored with microsecond resolution as ISO-8601 UTC text.
using TimePoint = std::chrono::time_point<std::chrono::system_clock, std::chrono::microseconds>;
TimePoint NowUtc();
// "2026-12-13T08:07:01.123456Z".
std::string FormatUtc(TimePoint time);
// Inverse of FormatUtc; throws std::invalid_argument naming the text when it does not parse.
TimePoint ParseUtc(std::string_view text);

// SHA-256 of an image file's bytes, 64 lowercase hex digits. Empty = no image.
using ImageHash = std::string;

struct WorkstationRecord {
  WorkstationId id;         // assigned by the store
  std::string name;         // unique, e.g. "station A (lathe)"
  std::string description;  // free text
  TimePoint created;        // set by the store when left at the epoch
};

enum class LengthUnit { kMillimetre, kMetre };
std::string_view ToString(LengthUnit unit);  // "mm", "m"

// A CAD model file, identified by the SHA-256 of its content.
struct CadModelRecord {
  CadModelId id;
  std::string content_hash;                    // SHA-256 of the file, 64 hex digits, unique
  std::string file_name;                       // original file name, e.g. "bracket.stl"
  LengthUnit units = LengthUnit::kMillimetre;  // unit of the file's coordinates
  std::string name;                            // human name, e.g. "bracket v2"
};

// A physical 3D marker. (type, code) is unique: code is the id printed on / encoded in it.
struct MarkerRecord {
  MarkerId id;
  std::string type;       // "artm-m", "artm-b", "qrcm", "fpm", "apriltag"
  std::int64_t code = 0;  // the marker's own id
  double size_mm = 0.0;   // edge length of the marker's pattern
};

struct RobotRecord {
  RobotId id;
  std::string serial;  // unique controller serial
  std::string model;   // e.g. "UR10"
};

struct CameraRigRecord {
  CameraRigId id;
  std::string serial;               // unique serial of the stereo rig
  std::string left_camera_serial;   // serial of the left (reference) camera
  std::string right_camera_serial;  // serial of the right camera
};

// Intrinsics of one camera (pinhole + Brown–Conrady), stored as a JSON document.
struct CameraParameters {
  int width_px = 0;
  int height_px = 0;
  std::array<double, 9> camera_matrix{};  // K, row-major, pixels
  std::vector<double> distortion;         // k1 k2 p1 p2 k3 ... (OpenCV order)
};

// One calibration view: the plate seen by both cameras.
struct StereoViewRecord {
  int view_index = 0;
  ImageHash left_image;   // may be empty
  ImageHash right_image;  // may be empty
  double rms_px = 0.0;    // reprojection RMS of this view
  bool accepted = true;
  std::string rejection_reason;  // empty when accepted
};

struct StereoCalibrationRecord {
  StereoCalibrationId id;
  CameraRigId rig;
  TimePoint created;    // set by the store when left at the epoch
  bool active = false;  // read back from the store; SaveStereoCalibration decides activation
  CameraParameters left;
  CameraParameters right;
  Pose right_from_left;          // extrinsics, metres
  double rms_px = 0.0;           // overall reprojection RMS
  double epipolar_rms_px = 0.0;  // RMS distance of points from their epipolar lines
  std::string notes;
  std::vector<StereoViewRecord> views;  // every view used, accepted or not
};

struct HandEyeViewRecord {
  int view_index = 0;
  Pose base_from_flange;   // as reported by the robot controller
  Pose camera_from_plate;  // plate pose measured by the stereo pair
  ImageHash image;         // left image, may be empty
  bool accepted = true;
  std::string rejection_reason;
};

struct HandEyeCalibrationRecord {
  HandEyeCalibrationId id;
  RobotId robot;
  CameraRigId rig;
  TimePoint created;
  bool active = false;
  Pose flange_from_camera;  // the hand-eye transform, metres
  std::string method;       // e.g. "tsai-lenz", "park-martin", "nonlinear"
  double translation_rms_mm = 0.0;
  double rotation_rms_deg = 0.0;
  std::vector<HandEyeViewRecord> views;
  // The robot kinematics flange_from_camera belongs to: identified DH parameters as JSON text
  // ({"a", "d", "alpha", "theta_offset"}: 6 numbers each, metres and radians); empty: the
  // controller's nominal kinematics (schema v2).
  std::string kinematics_json;
};

enum class MapKind { kMarkerToObject, kMarkerToMarker };  // M2O, M2M
enum class MapStatus { kActive, kArchived };
std::string_view ToString(MapKind kind);      // "M2O", "M2M"
std::string_view ToString(MapStatus status);  // "active", "archived"

// How a marker relation was estimated (engine/mapping: Eq. 51–52 view mean, or the joint
// estimate from every view at once).
enum class RelationMethod { kViewMean, kJoint };
std::string_view ToString(RelationMethod method);  // "view-mean", "joint"
// Inverse of ToString; nullopt for any other text.
std::optional<RelationMethod> ParseRelationMethod(std::string_view text);

// A 6x6 covariance, row-major, over [rx ry rz tx ty tz] (rad, m) of a right perturbation of the
// pose it belongs to (in the pose's source frame): T_true = T * Exp(delta) (mapping/map.h).
using Covariance6 = std::array<double, 36>;

struct MapQuality {
  int view_count = 0;           // views captured
  int accepted_view_count = 0;  // views that entered the map
  double rms_translation_mm = 0.0;
  double rms_rotation_deg = 0.0;
  double max_spread_translation_mm = 0.0;  // worst marker spread
  double max_spread_rotation_deg = 0.0;
};

// One marker's place in a map: marker_from_object for M2O; for M2M the "object" is the map's
// reference marker or virtual frame. A map may hold one relation per marker and method: the
// relations of the map's own `method` are the ones it is used with, the others are kept beside
// them for comparison (the view mean beside the joint estimate).
struct MapMarkerRecord {
  MarkerId marker;
  Pose marker_from_object;
  double spread_translation_mm = 0.0;  // RMS spread of the views' estimates about this one
  double spread_rotation_deg = 0.0;
  int observation_count = 0;  // marker observations (grabs) behind the relation
  // Schema 2 (maps of schema 1 read back with the defaults):
  RelationMethod method = RelationMethod::kViewMean;  // how the relation was estimated
  std::optional<Covariance6> covariance;  // of marker_from_object; nullopt: not recorded
  int view_count = 0;                     // views that contributed
  double max_translation_mm = 0.0;        // largest distance of a view's estimate from this one
  double max_rotation_deg = 0.0;
};

// One measurement behind a map: a marker (or, when `marker` is invalid, the object itself)
// seen in one grab of one view.
struct MapObservationRecord {
  int view_index = 0;
  MarkerId marker;          // invalid = the object (CAD detection)
  Pose camera_from_target;  // camera_from_marker or camera_from_object
  bool accepted = true;
  std::string rejection_reason;  // empty when accepted
  ImageHash image;               // left image, may be empty
  // Schema 2 (maps of schema 1 read back with the defaults):
  int grab_index = 0;  // grab within the view (0..K-1)
  // Rule id(s) behind the decision, comma-separated ("inconsistent_view", a detection flag's
  // rule, "technician"): why a rejected observation was rejected, or for an accepted one what
  // the automatic proposal had raised before the technician accepted it; empty otherwise.
  std::string rejection_rule;
  std::string technician_note;  // the technician's note on the view (may be empty)
  ImageHash right_image;        // may be empty
};

struct MapRecord {
  MapId id;
  WorkstationId workstation;
  MapKind kind = MapKind::kMarkerToObject;
  CadModelId object_model;  // required for M2O, invalid for M2M
  std::string name;
  TimePoint created;
  MapStatus status = MapStatus::kActive;
  MapQuality quality;
  std::vector<MapMarkerRecord> markers;
  std::vector<MapObservationRecord> observations;
  // Schema 2 (maps of schema 1 read back with the defaults):
  RelationMethod method = RelationMethod::kViewMean;  // the relations the map is used with
  MarkerId reference_marker;                          // M2M: the marker standing for the object
  std::vector<MarkerId> virtual_frame_markers;  // M2M without reference marker, in frame order
};

// A map without its markers and observations, for lists.
struct MapSummary {
  MapId id;
  WorkstationId workstation;
  MapKind kind = MapKind::kMarkerToObject;
  CadModelId object_model;
  std::string name;
  TimePoint created;
  MapStatus status = MapStatus::kActive;
  MapQuality quality;
  int marker_count = 0;  // markers with a relation (of any method)
  int observation_count = 0;
  RelationMethod method = RelationMethod::kViewMean;  // the relations the map is used with
};

enum class JobStatus { kRunning, kSucceeded, kFailed, kCancelled };
std::string_view ToString(JobStatus status);  // "running", "succeeded", "failed", "cancelled"

struct JobRecord {
  JobId id;
  WorkstationId workstation;
  MapId map;         // the map the job used, may be invalid
  RobotId robot;     // may be invalid
  std::string kind;  // e.g. "pick", "place"
  TimePoint started;
  std::optional<TimePoint> finished;
  JobStatus status = JobStatus::kRunning;
  std::string message;  // plain-language outcome
};

// One support point of a job (thesis section 4.6): where the robot looked from, what it saw and
// where it was sent next.
struct JobStepRecord {
  int step_index = 0;        // 0, 1, ... within the job; unique per job
  int support_point = 0;     // index of the support point
  Pose object_from_support;  // the support point's offset relative to the object
  Pose base_from_object_detected;
  Pose base_from_flange_commanded;
  double detection_ms = 0.0;  // image capture + detection time
  double motion_ms = 0.0;     // robot motion time
  TimePoint time;
};

// Every problem of a record at once, each naming the field, its value and the rule
// ("map.observations[3].rejection_reason is empty: a rejected observation needs its reason").
// The store runs these before writing and throws std::invalid_argument listing them.
std::vector<std::string> Validate(const WorkstationRecord& record);
std::vector<std::string> Validate(const CadModelRecord& record);
std::vector<std::string> Validate(const MarkerRecord& record);
std::vector<std::string> Validate(const RobotRecord& record);
std::vector<std::string> Validate(const CameraRigRecord& record);
std::vector<std::string> Validate(const StereoCalibrationRecord& record);
std::vector<std::string> Validate(const HandEyeCalibrationRecord& record);
std::vector<std::string> Validate(const MapRecord& record);
std::vector<std::string> Validate(const JobRecord& record);
std::vector<std::string> Validate(const JobStepRecord& record);

}  // namespace waymark::store

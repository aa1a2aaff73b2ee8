// SPDX-License-Identifier: GPL-3.0-or-later
// The SQLite store. Connection settings: WAL, foreign_keys=ON, synchronous=FULL, a busy
// timeout; every write in a transaction (BEGIN IMMEDIATE, so writers queue on the busy timeout
// instead of failing on a lock upgrade); statements prepared once per connection. One mutex
// per store object makes it safe to share between threads; separate objects on the same file
// (GUI reader, job writer) rely on WAL and the busy timeout.
#include "engine/store/sqlite_store.h"

#include <sqlite3.h>
#include <unistd.h>

#include <bit>
#include <cctype>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <nlohmann/json.hpp>

#include "engine/core/errors.h"
#include "engine/core/validation.h"
#include "engine/store/content_hash.h"
#include "engine/store/image_files_impl.h"
#include "engine/store/migrations_impl.h"
#include "engine/store/sqlite_impl.h"

namespace waymark::store {
namespace {

using sqlite::Blob;
using sqlite::Query;
using sqlite::ReadTransaction;
using sqlite::Transaction;

static_assert(std::endian::native == std::endian::little,
              "pose BLOBs are little-endian doubles; add byte swapping for this platform");

constexpr std::int64_t kApplicationId = 0x57594D4B;  // "WYMK" in the database header
constexpr std::size_t kPoseBytes = 12 * sizeof(double);

// docs/store.md, "Pose layout": rows 0..2 of the 4x4 matrix target_from_source, row-major.
std::array<std::uint8_t, kPoseBytes> EncodePose(const Pose& pose) {
  const Eigen::Matrix4d m = pose.matrix();
  std::array<double, 12> values{};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) values[4 * r + c] = m(r, c);
  }
  std::array<std::uint8_t, kPoseBytes> bytes{};
  std::memcpy(bytes.data(), values.data(), kPoseBytes);
  return bytes;
}

Pose DecodePose(std::span<const std::uint8_t> bytes, Frame target, Frame source,
                std::string_view column) {
  if (bytes.size() != kPoseBytes) {
    throw EnvironmentError(EnvironmentKind::kDatabase,
                           "stored pose '" + std::string(column) + "' has " +
                               std::to_string(bytes.size()) +
                               " bytes, expected 96: the database is damaged");
  }
  std::array<double, 12> values{};
  std::memcpy(values.data(), bytes.data(), kPoseBytes);
  Eigen::Matrix3d rotation;
  Eigen::Vector3d translation;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) rotation(r, c) = values[4 * r + c];
    translation[r] = values[4 * r + 3];
  }
  try {
    return Pose(rotation, translation, target, source);
  } catch (const std::invalid_argument& error) {
    throw EnvironmentError(EnvironmentKind::kDatabase, "stored pose '" + std::string(column) +
                                                           "' is not a rigid transform (" +
                                                           error.what() + ")");
  }
}

struct PoseBlob {
  explicit PoseBlob(const Pose& pose) : bytes(EncodePose(pose)) {}
  Blob blob() const { return Blob{bytes}; }
  std::array<std::uint8_t, kPoseBytes> bytes;
};

// docs/store.md, "Covariance layout": 36 little-endian doubles, row-major.
constexpr std::size_t kCovarianceBytes = 36 * sizeof(double);

struct CovarianceBlob {
  explicit CovarianceBlob(const std::optional<Covariance6>& covariance) {
    if (covariance) {
      bytes.emplace();
      std::memcpy(bytes->data(), covariance->data(), kCovarianceBytes);
    }
  }
  std::optional<Blob> blob() const {
    if (!bytes) return std::nullopt;
    return Blob{*bytes};
  }
  std::optional<std::array<std::uint8_t, kCovarianceBytes>> bytes;
};

std::optional<Covariance6> DecodeCovariance(const sqlite::Query& q, int column,
                                            std::string_view name) {
  if (q.IsNull(column)) return std::nullopt;
  const auto bytes = q.BlobView(column);
  if (bytes.size() != kCovarianceBytes) {
    throw EnvironmentError(EnvironmentKind::kDatabase,
                           "stored covariance '" + std::string(name) + "' has " +
                               std::to_string(bytes.size()) +
                               " bytes, expected 288: the database is damaged");
  }
  Covariance6 covariance{};
  std::memcpy(covariance.data(), bytes.data(), kCovarianceBytes);
  return covariance;
}

RelationMethod RelationMethodFromText(const std::string& text) {
  return ParseRelationMethod(text).value_or(RelationMethod::kViewMean);
}

std::string CameraToJson(const CameraParameters& camera) {
  nlohmann::json j;
  j["width_px"] = camera.width_px;
  j["height_px"] = camera.height_px;
  j["camera_matrix"] = camera.camera_matrix;
  j["distortion"] = camera.distortion;
  return j.dump();
}

CameraParameters CameraFromJson(const std::string& text, std::string_view column) {
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    CameraParameters camera;
    camera.width_px = j.at("width_px").get<int>();
    camera.height_px = j.at("height_px").get<int>();
    camera.camera_matrix = j.at("camera_matrix").get<std::array<double, 9>>();
    camera.distortion = j.at("distortion").get<std::vector<double>>();
    return camera;
  } catch (const nlohmann::json::exception& error) {
    throw EnvironmentError(
        EnvironmentKind::kDatabase,
        "stored camera parameters '" + std::string(column) + "' are damaged: " + error.what());
  }
}

template <typename Record>
void RequireValid(const Record& record, std::string_view what) {
  ThrowIfProblems("cannot save " + std::string(what), Validate(record));
}

TimePoint TimeOrNow(TimePoint time) { return time == TimePoint{} ? NowUtc() : time; }

TimePoint StoredTime(const std::string& text) {
  try {
    return ParseUtc(text);
  } catch (const std::invalid_argument&) {
    throw EnvironmentError(EnvironmentKind::kDatabase,
                           "stored time '" + text + "' does not parse: the database is damaged");
  }
}

MapKind MapKindFromText(const std::string& text) {
  return text == "M2M" ? MapKind::kMarkerToMarker : MapKind::kMarkerToObject;
}
MapStatus MapStatusFromText(const std::string& text) {
  return text == "archived" ? MapStatus::kArchived : MapStatus::kActive;
}
JobStatus JobStatusFromText(const std::string& text) {
  if (text == "succeeded") return JobStatus::kSucceeded;
  if (text == "failed") return JobStatus::kFailed;
  if (text == "cancelled") return JobStatus::kCancelled;
  return JobStatus::kRunning;
}

std::string PercentEncodePath(const std::string& path) {
  std::string out;
  for (const unsigned char c : path) {
    if (std::isalnum(c) || c == '/' || c == '.' || c == '-' || c == '_' || c == '~') {
      out.push_back(static_cast<char>(c));
    } else {
      static constexpr char kHex[] = "0123456789ABCDEF";
      out.push_back('%');
      out.push_back(kHex[c >> 4]);
      out.push_back(kHex[c & 0xf]);
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------------

class SqliteStore final : public Store {
 public:
  SqliteStore(std::filesystem::path path, const SqliteStoreOptions& options)
      : path_(std::move(path)),
        images_(options.image_directory.empty() ? DefaultImageDirectory(path_)
                                                : options.image_directory) {
    Open(options);
  }

  void Atomically(const std::function<void()>& work) override {
    std::lock_guard lock(mutex_);
    Transaction transaction(db(), depth_, "a group of changes");
    work();
    transaction.Commit();
  }

  // --- workstations --------------------------------------------------------------------------
  WorkstationId AddWorkstation(const WorkstationRecord& record) override {
    RequireValid(record, "workstation");
    std::lock_guard lock(mutex_);
    const std::string context = "adding workstation '" + record.name + "'";
    Transaction transaction(db(), depth_, context);
    Query(Sql("INSERT INTO workstations(name, description, created_utc) VALUES (?, ?, ?)"), context,
          record.name, record.description, FormatUtc(TimeOrNow(record.created)))
        .Run();
    const WorkstationId id(sqlite3_last_insert_rowid(db()));
    transaction.Commit();
    return id;
  }

  std::optional<WorkstationRecord> Workstation(WorkstationId id) override {
    std::lock_guard lock(mutex_);
    Query q(Sql("SELECT id, name, description, created_utc FROM workstations WHERE id = ?"),
            "reading a workstation", id);
    if (!q.Step()) return std::nullopt;
    return ReadWorkstation(q);
  }

  std::optional<WorkstationRecord> WorkstationByName(const std::string& name) override {
    std::lock_guard lock(mutex_);
    Query q(Sql("SELECT id, name, description, created_utc FROM workstations WHERE name = ?"),
            "reading a workstation", name);
    if (!q.Step()) return std::nullopt;
    return ReadWorkstation(q);
  }

  std::vector<WorkstationRecord> Workstations() override {
    std::lock_guard lock(mutex_);
    Query q(Sql("SELECT id, name, description, created_utc FROM workstations ORDER BY name"),
            "listing workstations");
    std::vector<WorkstationRecord> result;
    while (q.Step()) result.push_back(ReadWorkstation(q));
    return result;
  }

  void DeleteWorkstation(WorkstationId id) override {
    std::lock_guard lock(mutex_);
    const std::string context = "deleting workstation " + std::to_string(id.value());
    Transaction transaction(db(), depth_, context);
    const auto station = Workstation(id);
    Require(station.has_value(), "no workstation with id " + std::to_string(id.value()));
    const std::int64_t active_maps =
        Count(Sql("SELECT count(*) FROM maps WHERE workstation_id = ? AND status = 'active'"), id);
    Require(active_maps == 0, "workstation '" + station->name + "' has " +
                                  std::to_string(active_maps) +
                                  " active map(s): archive or delete them before deleting the "
                                  "workstation");
    const std::int64_t jobs = Count(Sql("SELECT count(*) FROM jobs WHERE workstation_id = ? OR "
                                        "map_id IN (SELECT id FROM maps WHERE workstation_id = ?)"),
                                    id, id);
    Require(jobs == 0, "workstation '" + station->name + "' has " + std::to_string(jobs) +
                           " job log(s) that refer to it or its maps: job logs are kept, so the "
                           "workstation cannot be deleted");
    Query(Sql("DELETE FROM workstations WHERE id = ?"), context, id).Run();
    transaction.Commit();
  }

  // --- CAD models, markers, robots, rigs ----------------------------------------------------
  CadModelId AddCadModel(const CadModelRecord& record) override {
    RequireValid(record, "CAD model");
    std::lock_guard lock(mutex_);
    const std::string context = "adding CAD model '" + record.name + "'";
    Transaction transaction(db(), depth_, context);
    Query(Sql("INSERT INTO cad_models(content_hash, file_name, units, name) VALUES (?, ?, ?, ?)"),
          context, record.content_hash, record.file_name, ToString(record.units), record.name)
        .Run();
    const CadModelId id(sqlite3_last_insert_rowid(db()));
    transaction.Commit();
    return id;
  }

  std::optional<CadModelRecord> CadModel(CadModelId id) override {
    std::lock_guard lock(mutex_);
    Query q(Sql("SELECT id, content_hash, file_name, units, name FROM cad_models WHERE id = ?"),
            "reading a CAD model", id);
    if (!q.Step()) return std::nullopt;
    return ReadCadModel(q);
  }

  std::optional<CadModelRecord> CadModelByHash(const std::string& content_hash) override {
    std::lock_guard lock(mutex_);
    Query q(Sql("SELECT id, content_hash, file_name, units, name FROM cad_models "
                "WHERE content_hash = ?"),
            "reading a CAD model", content_hash);
    if (!q.Step()) return std::nullopt;
    return ReadCadModel(q);
  }

  MarkerId AddMarker(const MarkerRecord& record) override {
    RequireValid(record, "marker");
    std::lock_guard lock(mutex_);
    const std::string context = "adding marker " + record.type + " " + std::to_string(record.code);
    Transaction transaction(db(), depth_, context);
    Query(Sql("INSERT INTO markers(type, code, size_mm) VALUES (?, ?, ?)"), context, record.type,
          record.code, record.size_mm)
        .Run();
    const MarkerId id(sqlite3_last_insert_rowid(db()));
    transaction.Commit();
    return id;
  }

  std::optional<MarkerRecord> Marker(MarkerId id) override {
    std::lock_guard lock(mutex_);
    Query q(Sql("SELECT id, type, code, size_mm FROM markers WHERE id = ?"), "reading a marker",
            id);
    if (!q.Step()) return std::nullopt;
    return ReadMarker(q);
  }

  std::optional<MarkerRecord> MarkerByCode(const std::string& type, std::int64_t code) override {
    std::lock_guard lock(mutex_);
    Query q(Sql("SELECT id, type, code, size_mm FROM markers WHERE type = ? AND code = ?"),
            "reading a marker", type, code);
    if (!q.Step()) return std::nullopt;
    return ReadMarker(q);
  }

  std::vector<MarkerRecord> Markers() override {
    std::lock_guard lock(mutex_);
    Query q(Sql("SELECT id, type, code, size_mm FROM markers ORDER BY type, code"),
            "listing markers");
    std::vector<MarkerRecord> result;
    while (q.Step()) result.push_back(ReadMarker(q));
    return result;
  }

  RobotId AddRobot(const RobotRecord& record) override {
    RequireValid(record, "robot");
    std::lock_guard lock(mutex_);
    const std::string context = "adding robot '" + record.serial + "'";
    Transaction transaction(db(), depth_, context);
    Query(Sql("INSERT INTO robots(serial, model) VALUES (?, ?)"), context, record.serial,
          record.model)
        .Run();
    const RobotId id(sqlite3_last_insert_rowid(db()));
    transaction.Commit();
    return id;
  }

  std::optional<RobotRecord> Robot(RobotId id) override {
    std::lock_guard lock(mutex_);
    Query q(Sql("SELECT id, serial, model FROM robots WHERE id = ?"), "reading a robot", id);
    if (!q.Step()) return std::nullopt;
    return RobotRecord{q.IdColumn<RobotTag>(0), q.Text(1), q.Text(2)};
  }

  std::optional<RobotRecord> RobotBySerial(const std::string& serial) override {
    std::lock_guard lock(mutex_);
    Query q(Sql("SELECT id, serial, model FROM robots WHERE serial = ?"), "reading a robot",
            serial);
    if (!q.Step()) return std::nullopt;
    return RobotRecord{q.IdColumn<RobotTag>(0), q.Text(1), q.Text(2)};
  }

  CameraRigId AddCameraRig(const CameraRigRecord& record) override {
    RequireValid(record, "camera rig");
    std::lock_guard lock(mutex_);
    const std::string context = "adding camera rig '" + record.serial + "'";
    Transaction transaction(db(), depth_, context);
    Query(Sql("INSERT INTO camera_rigs(serial, left_camera_serial, right_camera_serial) "
              "VALUES (?, ?, ?)"),
          context, record.serial, record.left_camera_serial, record.right_camera_serial)
        .Run();
    const CameraRigId id(sqlite3_last_insert_rowid(db()));
    transaction.Commit();
    return id;
  }

  std::optional<CameraRigRecord> CameraRig(CameraRigId id) override {
    std::lock_guard lock(mutex_);
    Query q(Sql("SELECT id, serial, left_camera_serial, right_camera_serial FROM camera_rigs "
                "WHERE id = ?"),
            "reading a camera rig", id);
    if (!q.Step()) return std::nullopt;
    return CameraRigRecord{q.IdColumn<CameraRigTag>(0), q.Text(1), q.Text(2), q.Text(3)};
  }

  std::optional<CameraRigRecord> CameraRigBySerial(const std::string& serial) override {
    std::lock_guard lock(mutex_);
    Query q(Sql("SELECT id, serial, left_camera_serial, right_camera_serial FROM camera_rigs "
                "WHERE serial = ?"),
            "reading a camera rig", serial);
    if (!q.Step()) return std::nullopt;
    return CameraRigRecord{q.IdColumn<CameraRigTag>(0), q.Text(1), q.Text(2), q.Text(3)};
  }

  std::vector<RobotRecord> Robots() override {
    std::lock_guard lock(mutex_);
    Query q(Sql("SELECT id, serial, model FROM robots ORDER BY id"), "listing robots");
    std::vector<RobotRecord> result;
    while (q.Step()) result.push_back(RobotRecord{q.IdColumn<RobotTag>(0), q.Text(1), q.Text(2)});
    return result;
  }

  std::vector<CameraRigRecord> CameraRigs() override {
    std::lock_guard lock(mutex_);
    Query q(Sql("SELECT id, serial, left_camera_serial, right_camera_serial FROM camera_rigs "
                "ORDER BY id"),
            "listing camera rigs");
    std::vector<CameraRigRecord> result;
    while (q.Step()) {
      result.push_back(
          CameraRigRecord{q.IdColumn<CameraRigTag>(0), q.Text(1), q.Text(2), q.Text(3)});
    }
    return result;
  }

  // --- stereo calibrations -------------------------------------------------------------------
  StereoCalibrationId SaveStereoCalibration(const StereoCalibrationRecord& record,
                                            bool activate) override {
    RequireValid(record, "stereo calibration");
    std::lock_guard lock(mutex_);
    const std::string context = "saving a stereo calibration";
    Transaction transaction(db(), depth_, context);
    Require(CameraRig(record.rig).has_value(),
            "stereo_calibration.rig = " + std::to_string(record.rig.value()) +
                ": no such camera rig in the store");
    for (std::size_t i = 0; i < record.views.size(); ++i) {
      RequireImageKnown("stereo_calibration.views[" + std::to_string(i) + "].left_image",
                        record.views[i].left_image);
      RequireImageKnown("stereo_calibration.views[" + std::to_string(i) + "].right_image",
                        record.views[i].right_image);
    }
    if (activate) {
      Query(Sql("UPDATE stereo_calibrations SET is_active = 0 WHERE rig_id = ? AND is_active = 1"),
            context, record.rig)
          .Run();
    }
    Query(Sql("INSERT INTO stereo_calibrations(rig_id, created_utc, is_active, rms_px, "
              "epipolar_rms_px, view_count, image_width_px, image_height_px, left_camera, "
              "right_camera, right_from_left, notes) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)"),
          context, record.rig, FormatUtc(TimeOrNow(record.created)), activate, record.rms_px,
          record.epipolar_rms_px, static_cast<std::int64_t>(record.views.size()),
          record.left.width_px, record.left.height_px, CameraToJson(record.left),
          CameraToJson(record.right), PoseBlob(record.right_from_left).blob(), record.notes)
        .Run();
    const StereoCalibrationId id(sqlite3_last_insert_rowid(db()));
    auto& insert_view =
        Sql("INSERT INTO stereo_calibration_views(calibration_id, view_index, left_image, "
            "right_image, rms_px, accepted, rejection_reason) VALUES (?, ?, ?, ?, ?, ?, ?)");
    for (const auto& view : record.views) {
      Query(insert_view, context, id, view.view_index, OptionalText(view.left_image),
            OptionalText(view.right_image), view.rms_px, view.accepted, view.rejection_reason)
          .Run();
    }
    transaction.Commit();
    return id;
  }

  void ActivateStereoCalibration(StereoCalibrationId id) override {
    std::lock_guard lock(mutex_);
    const std::string context = "activating stereo calibration " + std::to_string(id.value());
    Transaction transaction(db(), depth_, context);
    Query rig(Sql("SELECT rig_id FROM stereo_calibrations WHERE id = ?"), context, id);
    Require(rig.Step(), "no stereo calibration with id " + std::to_string(id.value()));
    const std::int64_t rig_id = rig.Integer(0);
    Query(Sql("UPDATE stereo_calibrations SET is_active = 0 WHERE rig_id = ? AND is_active = 1"),
          context, rig_id)
        .Run();
    Query(Sql("UPDATE stereo_calibrations SET is_active = 1 WHERE id = ?"), context, id).Run();
    transaction.Commit();
  }

  std::optional<StereoCalibrationRecord> StereoCalibration(StereoCalibrationId id) override {
    std::lock_guard lock(mutex_);
    ReadTransaction snapshot(db(), depth_, "reading a stereo calibration");
    return ReadStereoCalibration(id);
  }

  std::optional<StereoCalibrationRecord> ActiveStereoCalibration(CameraRigId rig) override {
    std::lock_guard lock(mutex_);
    ReadTransaction snapshot(db(), depth_, "reading the active stereo calibration");
    StereoCalibrationId id;
    {
      Query q(Sql("SELECT id FROM stereo_calibrations WHERE rig_id = ? AND is_active = 1"),
              "reading the active stereo calibration", rig);
      if (!q.Step()) return std::nullopt;
      id = q.IdColumn<StereoCalibrationTag>(0);
    }
    return ReadStereoCalibration(id);
  }

  std::vector<StereoCalibrationRecord> StereoCalibrationHistory(CameraRigId rig) override {
    std::lock_guard lock(mutex_);
    ReadTransaction snapshot(db(), depth_, "reading the stereo calibration history");
    std::vector<StereoCalibrationId> ids;
    {
      Query q(Sql("SELECT id FROM stereo_calibrations WHERE rig_id = ? "
                  "ORDER BY created_utc DESC, id DESC"),
              "reading the stereo calibration history", rig);
      while (q.Step()) ids.push_back(q.IdColumn<StereoCalibrationTag>(0));
    }
    std::vector<StereoCalibrationRecord> result;
    for (const auto id : ids) result.push_back(*ReadStereoCalibration(id));
    return result;
  }

  // --- hand-eye calibrations -----------------------------------------------------------------
  HandEyeCalibrationId SaveHandEyeCalibration(const HandEyeCalibrationRecord& record,
                                              bool activate) override {
    RequireValid(record, "hand-eye calibration");
    std::lock_guard lock(mutex_);
    const std::string context = "saving a hand-eye calibration";
    Transaction transaction(db(), depth_, context);
    Require(Robot(record.robot).has_value(),
            "hand_eye.robot = " + std::to_string(record.robot.value()) +
                ": no such robot in the store");
    Require(CameraRig(record.rig).has_value(),
            "hand_eye.rig = " + std::to_string(record.rig.value()) +
                ": no such camera rig in the store");
    for (std::size_t i = 0; i < record.views.size(); ++i) {
      RequireImageKnown("hand_eye.views[" + std::to_string(i) + "].image", record.views[i].image);
    }
    if (activate) {
      Query(Sql("UPDATE hand_eye_calibrations SET is_active = 0 "
                "WHERE robot_id = ? AND rig_id = ? AND is_active = 1"),
            context, record.robot, record.rig)
          .Run();
    }
    Query(Sql("INSERT INTO hand_eye_calibrations(robot_id, rig_id, created_utc, is_active, "
              "method, translation_rms_mm, rotation_rms_deg, view_count, flange_from_camera, "
              "kinematics) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)"),
          context, record.robot, record.rig, FormatUtc(TimeOrNow(record.created)), activate,
          record.method, record.translation_rms_mm, record.rotation_rms_deg,
          static_cast<std::int64_t>(record.views.size()),
          PoseBlob(record.flange_from_camera).blob(), record.kinematics_json)
        .Run();
    const HandEyeCalibrationId id(sqlite3_last_insert_rowid(db()));
    auto& insert_view =
        Sql("INSERT INTO hand_eye_views(calibration_id, view_index, base_from_flange, "
            "camera_from_plate, image, accepted, rejection_reason) VALUES (?, ?, ?, ?, ?, ?, ?)");
    for (const auto& view : record.views) {
      Query(insert_view, context, id, view.view_index, PoseBlob(view.base_from_flange).blob(),
            PoseBlob(view.camera_from_plate).blob(), OptionalText(view.image), view.accepted,
            view.rejection_reason)
          .Run();
    }
    transaction.Commit();
    return id;
  }

  void ActivateHandEyeCalibration(HandEyeCalibrationId id) override {
    std::lock_guard lock(mutex_);
    const std::string context = "activating hand-eye calibration " + std::to_string(id.value());
    Transaction transaction(db(), depth_, context);
    Query pair(Sql("SELECT robot_id, rig_id FROM hand_eye_calibrations WHERE id = ?"), context, id);
    Require(pair.Step(), "no hand-eye calibration with id " + std::to_string(id.value()));
    Query(Sql("UPDATE hand_eye_calibrations SET is_active = 0 "
              "WHERE robot_id = ? AND rig_id = ? AND is_active = 1"),
          context, pair.Integer(0), pair.Integer(1))
        .Run();
    Query(Sql("UPDATE hand_eye_calibrations SET is_active = 1 WHERE id = ?"), context, id).Run();
    transaction.Commit();
  }

  std::optional<HandEyeCalibrationRecord> HandEyeCalibration(HandEyeCalibrationId id) override {
    std::lock_guard lock(mutex_);
    ReadTransaction snapshot(db(), depth_, "reading a hand-eye calibration");
    return ReadHandEye(id);
  }

  std::optional<HandEyeCalibrationRecord> ActiveHandEye(RobotId robot, CameraRigId rig) override {
    std::lock_guard lock(mutex_);
    ReadTransaction snapshot(db(), depth_, "reading the active hand-eye calibration");
    HandEyeCalibrationId id;
    {
      Query q(Sql("SELECT id FROM hand_eye_calibrations "
                  "WHERE robot_id = ? AND rig_id = ? AND is_active = 1"),
              "reading the active hand-eye calibration", robot, rig);
      if (!q.Step()) return std::nullopt;
      id = q.IdColumn<HandEyeCalibrationTag>(0);
    }
    return ReadHandEye(id);
  }

  std::vector<HandEyeCalibrationRecord> HandEyeHistory(RobotId robot, CameraRigId rig) override {
    std::lock_guard lock(mutex_);
    ReadTransaction snapshot(db(), depth_, "reading the hand-eye history");
    std::vector<HandEyeCalibrationId> ids;
    {
      Query q(Sql("SELECT id FROM hand_eye_calibrations WHERE robot_id = ? AND rig_id = ? "
                  "ORDER BY created_utc DESC, id DESC"),
              "reading the hand-eye history", robot, rig);
      while (q.Step()) ids.push_back(q.IdColumn<HandEyeCalibrationTag>(0));
    }
    std::vector<HandEyeCalibrationRecord> result;
    for (const auto id : ids) result.push_back(*ReadHandEye(id));
    return result;
  }

  // --- maps ----------------------------------------------------------------------------------
  MapId SaveMap(const MapRecord& record) override {
    RequireValid(record, "map");
    std::lock_guard lock(mutex_);
    const std::string context = "saving map '" + record.name + "'";
    Transaction transaction(db(), depth_, context);
    Require(Count(Sql("SELECT count(*) FROM workstations WHERE id = ?"), record.workstation) == 1,
            "map.workstation = " + std::to_string(record.workstation.value()) +
                ": no such workstation in the store");
    if (record.object_model.IsValid()) {
      Require(Count(Sql("SELECT count(*) FROM cad_models WHERE id = ?"), record.object_model) == 1,
              "map.object_model = " + std::to_string(record.object_model.value()) +
                  ": no such CAD model in the store");
    }
    auto& marker_exists = Sql("SELECT count(*) FROM markers WHERE id = ?");
    for (std::size_t i = 0; i < record.markers.size(); ++i) {
      Require(Count(marker_exists, record.markers[i].marker) == 1,
              "map.markers[" + std::to_string(i) +
                  "].marker = " + std::to_string(record.markers[i].marker.value()) +
                  ": no such marker in the store");
    }
    for (std::size_t i = 0; i < record.observations.size(); ++i) {
      const auto& observation = record.observations[i];
      if (observation.marker.IsValid()) {
        Require(Count(marker_exists, observation.marker) == 1,
                "map.observations[" + std::to_string(i) + "].marker = " +
                    std::to_string(observation.marker.value()) + ": no such marker in the store");
      }
      RequireImageKnown("map.observations[" + std::to_string(i) + "].image", observation.image);
      RequireImageKnown("map.observations[" + std::to_string(i) + "].right_image",
                        observation.right_image);
    }
    if (record.reference_marker.IsValid()) {
      Require(Count(marker_exists, record.reference_marker) == 1,
              "map.reference_marker = " + std::to_string(record.reference_marker.value()) +
                  ": no such marker in the store");
    }
    for (std::size_t i = 0; i < record.virtual_frame_markers.size(); ++i) {
      Require(Count(marker_exists, record.virtual_frame_markers[i]) == 1,
              "map.virtual_frame_markers[" + std::to_string(i) +
                  "] = " + std::to_string(record.virtual_frame_markers[i].value()) +
                  ": no such marker in the store");
    }
    const MapQuality& q = record.quality;
    Query(Sql("INSERT INTO maps(workstation_id, kind, cad_model_id, name, created_utc, status, "
              "view_count, accepted_view_count, rms_translation_mm, rms_rotation_deg, "
              "max_spread_translation_mm, max_spread_rotation_deg, method, reference_marker_id) "
              "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)"),
          context, record.workstation, ToString(record.kind), record.object_model, record.name,
          FormatUtc(TimeOrNow(record.created)), ToString(record.status), q.view_count,
          q.accepted_view_count, q.rms_translation_mm, q.rms_rotation_deg,
          q.max_spread_translation_mm, q.max_spread_rotation_deg, ToString(record.method),
          record.reference_marker)
        .Run();
    const MapId id(sqlite3_last_insert_rowid(db()));
    auto& insert_frame_marker =
        Sql("INSERT INTO map_frame_markers(map_id, position, marker_id) VALUES (?, ?, ?)");
    for (std::size_t i = 0; i < record.virtual_frame_markers.size(); ++i) {
      Query(insert_frame_marker, context, id, static_cast<std::int64_t>(i),
            record.virtual_frame_markers[i])
          .Run();
    }
    auto& insert_marker =
        Sql("INSERT INTO map_markers(map_id, marker_id, method, marker_from_object, covariance, "
            "spread_translation_mm, spread_rotation_deg, max_translation_mm, max_rotation_deg, "
            "view_count, observation_count) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
    for (const auto& marker : record.markers) {
      const CovarianceBlob covariance(marker.covariance);
      Query(insert_marker, context, id, marker.marker, ToString(marker.method),
            PoseBlob(marker.marker_from_object).blob(), covariance.blob(),
            marker.spread_translation_mm, marker.spread_rotation_deg, marker.max_translation_mm,
            marker.max_rotation_deg, marker.view_count, marker.observation_count)
          .Run();
    }
    auto& insert_observation =
        Sql("INSERT INTO map_observations(map_id, view_index, marker_id, camera_from_target, "
            "accepted, rejection_reason, image, grab_index, rejection_rule, technician_note, "
            "right_image) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
    for (const auto& observation : record.observations) {
      Query(insert_observation, context, id, observation.view_index, observation.marker,
            PoseBlob(observation.camera_from_target).blob(), observation.accepted,
            observation.rejection_reason, OptionalText(observation.image), observation.grab_index,
            observation.rejection_rule, observation.technician_note,
            OptionalText(observation.right_image))
          .Run();
    }
    transaction.Commit();
    return id;
  }

  std::optional<MapRecord> Map(MapId id) override {
    std::lock_guard lock(mutex_);
    ReadTransaction snapshot(db(), depth_, "reading a map");
    MapRecord map;
    {
      Query q(Sql(std::string(kMapColumns) + " FROM maps WHERE id = ?"), "reading a map", id);
      if (!q.Step()) return std::nullopt;
      ReadMapColumns(q, map);
    }
    {
      // Marker codes give the marker frames their index.
      // Relations of the map's method first (view-mean sorts before joint otherwise).
      Query q(Sql("SELECT mm.marker_id, mm.marker_from_object, mm.spread_translation_mm, "
                  "mm.spread_rotation_deg, mm.observation_count, mk.code, mm.method, "
                  "mm.covariance, mm.view_count, mm.max_translation_mm, mm.max_rotation_deg "
                  "FROM map_markers mm JOIN markers mk ON mk.id = mm.marker_id "
                  "WHERE mm.map_id = ? ORDER BY mm.method <> ?, mm.method, mm.marker_id"),
              "reading a map's markers", id, ToString(map.method));
      while (q.Step()) {
        const Frame source =
            map.kind == MapKind::kMarkerToObject ? Frame::Object() : Frame::Unspecified();
        MapMarkerRecord marker;
        marker.marker = q.IdColumn<MarkerTag>(0);
        marker.marker_from_object =
            DecodePose(q.BlobView(1), Frame::Marker(static_cast<std::int32_t>(q.Integer(5))),
                       source, "map_markers.marker_from_object");
        marker.spread_translation_mm = q.Real(2);
        marker.spread_rotation_deg = q.Real(3);
        marker.observation_count = static_cast<int>(q.Integer(4));
        marker.method = RelationMethodFromText(q.Text(6));
        marker.covariance = DecodeCovariance(q, 7, "map_markers.covariance");
        marker.view_count = static_cast<int>(q.Integer(8));
        marker.max_translation_mm = q.Real(9);
        marker.max_rotation_deg = q.Real(10);
        map.markers.push_back(std::move(marker));
      }
    }
    {
      Query q(Sql("SELECT marker_id FROM map_frame_markers WHERE map_id = ? ORDER BY position"),
              "reading a map's frame markers", id);
      while (q.Step()) map.virtual_frame_markers.push_back(q.IdColumn<MarkerTag>(0));
    }
    {
      Query q(Sql("SELECT o.view_index, o.marker_id, o.camera_from_target, o.accepted, "
                  "o.rejection_reason, o.image, mk.code, o.grab_index, o.rejection_rule, "
                  "o.technician_note, o.right_image FROM map_observations o "
                  "LEFT JOIN markers mk ON mk.id = o.marker_id WHERE o.map_id = ? ORDER BY o.id"),
              "reading a map's observations", id);
      while (q.Step()) {
        MapObservationRecord observation;
        observation.view_index = static_cast<int>(q.Integer(0));
        observation.marker = q.IdColumn<MarkerTag>(1);
        const Frame target = observation.marker.IsValid()
                                 ? Frame::Marker(static_cast<std::int32_t>(q.Integer(6)))
                                 : Frame::Object();
        observation.camera_from_target = DecodePose(q.BlobView(2), Frame::Camera(), target,
                                                    "map_observations.camera_from_target");
        observation.accepted = q.Integer(3) != 0;
        observation.rejection_reason = q.Text(4);
        observation.image = q.Text(5);
        observation.grab_index = static_cast<int>(q.Integer(7));
        observation.rejection_rule = q.Text(8);
        observation.technician_note = q.Text(9);
        observation.right_image = q.Text(10);
        map.observations.push_back(std::move(observation));
      }
    }
    return map;
  }

  std::vector<MapSummary> MapsOf(WorkstationId workstation) override {
    std::lock_guard lock(mutex_);
    Query q(Sql(std::string(kMapColumns) +
                ", (SELECT count(DISTINCT marker_id) FROM map_markers WHERE map_id = maps.id), "
                "(SELECT count(*) FROM map_observations WHERE map_id = maps.id) "
                "FROM maps WHERE workstation_id = ? ORDER BY created_utc DESC, id DESC"),
            "listing maps", workstation);
    std::vector<MapSummary> result;
    while (q.Step()) {
      MapRecord map;
      ReadMapColumns(q, map);
      result.push_back(MapSummary{map.id, map.workstation, map.kind, map.object_model, map.name,
                                  map.created, map.status, map.quality,
                                  static_cast<int>(q.Integer(15)), static_cast<int>(q.Integer(16)),
                                  map.method});
    }
    return result;
  }

  void SetMapStatus(MapId id, MapStatus status) override {
    std::lock_guard lock(mutex_);
    const std::string context = "changing the status of map " + std::to_string(id.value());
    Transaction transaction(db(), depth_, context);
    Query(Sql("UPDATE maps SET status = ? WHERE id = ?"), context, ToString(status), id).Run();
    Require(sqlite3_changes(db()) == 1, "no map with id " + std::to_string(id.value()));
    transaction.Commit();
  }

  void DeleteMap(MapId id) override {
    std::lock_guard lock(mutex_);
    const std::string context = "deleting map " + std::to_string(id.value());
    Transaction transaction(db(), depth_, context);
    Require(Count(Sql("SELECT count(*) FROM maps WHERE id = ?"), id) == 1,
            "no map with id " + std::to_string(id.value()));
    const std::int64_t jobs = Count(Sql("SELECT count(*) FROM jobs WHERE map_id = ?"), id);
    Require(jobs == 0, "map " + std::to_string(id.value()) + " is used by " + std::to_string(jobs) +
                           " job log(s) and is kept with them: archive it instead");
    Query(Sql("DELETE FROM maps WHERE id = ?"), context, id).Run();
    transaction.Commit();
  }

  // --- jobs ----------------------------------------------------------------------------------
  JobId StartJob(const JobRecord& record) override {
    RequireValid(record, "job");
    std::lock_guard lock(mutex_);
    const std::string context = "starting a job log";
    Transaction transaction(db(), depth_, context);
    Require(Count(Sql("SELECT count(*) FROM workstations WHERE id = ?"), record.workstation) == 1,
            "job.workstation = " + std::to_string(record.workstation.value()) +
                ": no such workstation in the store");
    Query(Sql("INSERT INTO jobs(workstation_id, map_id, robot_id, kind, started_utc, "
              "finished_utc, status, message) VALUES (?, ?, ?, ?, ?, ?, ?, ?)"),
          context, record.workstation, record.map, record.robot, record.kind,
          FormatUtc(TimeOrNow(record.started)),
          record.finished ? std::optional<std::string>(FormatUtc(*record.finished)) : std::nullopt,
          ToString(record.status), record.message)
        .Run();
    const JobId id(sqlite3_last_insert_rowid(db()));
    transaction.Commit();
    return id;
  }

  void AppendJobStep(JobId job, const JobStepRecord& step) override {
    RequireValid(step, "job step");
    std::lock_guard lock(mutex_);
    const std::string context = "logging step " + std::to_string(step.step_index) + " of job " +
                                std::to_string(job.value());
    Transaction transaction(db(), depth_, context);
    Require(Count(Sql("SELECT count(*) FROM jobs WHERE id = ?"), job) == 1,
            "no job with id " + std::to_string(job.value()));
    Query(Sql("INSERT INTO job_steps(job_id, step_index, support_point, object_from_support, "
              "base_from_object_detected, base_from_flange_commanded, detection_ms, motion_ms, "
              "time_utc) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)"),
          context, job, step.step_index, step.support_point,
          PoseBlob(step.object_from_support).blob(),
          PoseBlob(step.base_from_object_detected).blob(),
          PoseBlob(step.base_from_flange_commanded).blob(), step.detection_ms, step.motion_ms,
          FormatUtc(TimeOrNow(step.time)))
        .Run();
    transaction.Commit();
  }

  void FinishJob(JobId job, JobStatus status, const std::string& message) override {
    Require(status != JobStatus::kRunning, "FinishJob needs a final status, got 'running'");
    std::lock_guard lock(mutex_);
    const std::string context = "finishing job " + std::to_string(job.value());
    Transaction transaction(db(), depth_, context);
    Query(Sql("UPDATE jobs SET status = ?, message = ?, finished_utc = ? WHERE id = ?"), context,
          ToString(status), message, FormatUtc(NowUtc()), job)
        .Run();
    Require(sqlite3_changes(db()) == 1, "no job with id " + std::to_string(job.value()));
    transaction.Commit();
  }

  std::optional<JobRecord> Job(JobId id) override {
    std::lock_guard lock(mutex_);
    Query q(Sql(std::string(kJobColumns) + " WHERE id = ?"), "reading a job", id);
    if (!q.Step()) return std::nullopt;
    return ReadJob(q);
  }

  std::vector<JobRecord> Jobs(const JobQuery& query) override {
    Require(query.limit >= 0, "JobQuery.limit = " + std::to_string(query.limit) + ": must be >= 0");
    std::lock_guard lock(mutex_);
    const std::int64_t limit = query.limit == 0 ? -1 : query.limit;
    std::vector<JobRecord> result;
    if (query.workstation) {
      Query q(Sql(std::string(kJobColumns) +
                  " WHERE workstation_id = ? ORDER BY started_utc DESC, id DESC LIMIT ?"),
              "listing jobs", *query.workstation, limit);
      while (q.Step()) result.push_back(ReadJob(q));
    } else {
      Query q(Sql(std::string(kJobColumns) + " ORDER BY started_utc DESC, id DESC LIMIT ?"),
              "listing jobs", limit);
      while (q.Step()) result.push_back(ReadJob(q));
    }
    return result;
  }

  std::vector<JobStepRecord> JobSteps(JobId job) override {
    std::lock_guard lock(mutex_);
    Query q(Sql("SELECT step_index, support_point, object_from_support, "
                "base_from_object_detected, base_from_flange_commanded, detection_ms, motion_ms, "
                "time_utc FROM job_steps WHERE job_id = ? ORDER BY step_index"),
            "reading a job log", job);
    std::vector<JobStepRecord> steps;
    while (q.Step()) {
      JobStepRecord step;
      step.step_index = static_cast<int>(q.Integer(0));
      step.support_point = static_cast<int>(q.Integer(1));
      step.object_from_support = DecodePose(q.BlobView(2), Frame::Object(), Frame::Unspecified(),
                                            "job_steps.object_from_support");
      step.base_from_object_detected = DecodePose(q.BlobView(3), Frame::Base(), Frame::Object(),
                                                  "job_steps.base_from_object_detected");
      step.base_from_flange_commanded = DecodePose(q.BlobView(4), Frame::Base(), Frame::Flange(),
                                                   "job_steps.base_from_flange_commanded");
      step.detection_ms = q.Real(5);
      step.motion_ms = q.Real(6);
      step.time = StoredTime(q.Text(7));
      steps.push_back(std::move(step));
    }
    return steps;
  }

  // --- images --------------------------------------------------------------------------------
  ImageHash PutImage(std::span<const std::uint8_t> bytes) override {
    std::lock_guard lock(mutex_);
    const std::string context = "storing an image";
    // The write lock is held while the file is written, so CollectImageGarbage (which takes
    // the same lock) never sees a file that is durable but not yet recorded by a live writer.
    Transaction transaction(db(), depth_, context);
    const std::string hash = images_.Write(bytes);
    Query(Sql("INSERT OR IGNORE INTO images(hash, byte_size, created_utc) VALUES (?, ?, ?)"),
          context, hash, static_cast<std::int64_t>(bytes.size()), FormatUtc(NowUtc()))
        .Run();
    transaction.Commit();
    return hash;
  }

  std::vector<std::uint8_t> ReadImage(const ImageHash& hash) override {
    {
      std::lock_guard lock(mutex_);
      Require(Count(Sql("SELECT count(*) FROM images WHERE hash = ?"), hash) == 1,
              "image '" + hash + "' is not in the store");
    }
    return images_.Read(hash);
  }

  ImageGcReport CollectImageGarbage(std::chrono::seconds min_age) override {
    Require(min_age.count() >= 0, "min_age must be >= 0 s");
    std::lock_guard lock(mutex_);
    const std::string context = "collecting unreferenced images";
    ImageGcReport report;
    Transaction transaction(db(), depth_, context);
    const std::string cutoff = FormatUtc(NowUtc() - std::chrono::microseconds(min_age));
    std::vector<std::string> unreferenced;
    {
      Query q(Sql(std::string("SELECT hash FROM images WHERE created_utc < ? AND ") +
                  kUnreferencedImage),
              context, cutoff);
      while (q.Step()) unreferenced.push_back(q.Text(0));
    }
    auto& remove_row = Sql("DELETE FROM images WHERE hash = ?");
    for (const auto& hash : unreferenced) {
      Query(remove_row, context, hash).Run();
      ++report.rows_removed;
    }
    // Files without a record: removed images, and leftovers of writers that crashed between
    // writing the file and committing. Done under the write lock (see PutImage).
    auto& has_row = Sql("SELECT count(*) FROM images WHERE hash = ?");
    for (const auto& name : images_.List()) {
      const bool temporary = ImageDirectory::IsTemporaryName(name);
      if (!temporary && !IsContentHash(name)) continue;  // not ours: never touched
      if (!temporary && Count(has_row, name) == 1) continue;
      const std::filesystem::path file = images_.path() / name;
      std::error_code error;
      const auto size = std::filesystem::file_size(file, error);
      if (std::filesystem::remove(file, error)) {
        ++report.files_removed;
        report.bytes_removed +=
            static_cast<std::int64_t>(size == static_cast<std::uintmax_t>(-1) ? 0 : size);
      }
    }
    transaction.Commit();
    return report;
  }

  // --- maintenance ---------------------------------------------------------------------------
  StoreInfo Info() override {
    std::lock_guard lock(mutex_);
    ReadTransaction snapshot(db(), depth_, "reading database information");
    StoreInfo info;
    info.database_path = path_;
    info.image_directory = images_.path();
    info.schema_version = static_cast<int>(Pragma("PRAGMA user_version"));
    info.sqlite_version = sqlite3_libversion();
    info.journal_mode = sqlite::QueryTextColumn(db(), "PRAGMA journal_mode", "info").front();
    info.page_size = Pragma("PRAGMA page_size");
    info.page_count = Pragma("PRAGMA page_count");
    info.workstations = Pragma("SELECT count(*) FROM workstations");
    info.maps = Pragma("SELECT count(*) FROM maps");
    info.observations = Pragma("SELECT count(*) FROM map_observations");
    info.stereo_calibrations = Pragma("SELECT count(*) FROM stereo_calibrations");
    info.hand_eye_calibrations = Pragma("SELECT count(*) FROM hand_eye_calibrations");
    info.jobs = Pragma("SELECT count(*) FROM jobs");
    info.job_steps = Pragma("SELECT count(*) FROM job_steps");
    info.images = Pragma("SELECT count(*) FROM images");
    info.image_bytes = Pragma("SELECT coalesce(sum(byte_size), 0) FROM images");
    return info;
  }

  CheckReport Check() override {
    std::lock_guard lock(mutex_);
    ReadTransaction snapshot(db(), depth_, "checking the database");
    CheckReport report;
    for (const auto& line :
         sqlite::QueryTextColumn(db(), "PRAGMA integrity_check", "checking the database")) {
      if (line != "ok") report.problems.push_back("integrity_check: " + line);
    }
    {
      Query q(Sql("PRAGMA foreign_key_check"), "checking foreign keys");
      while (q.Step()) {
        report.problems.push_back("foreign key: table " + q.Text(0) + " row " +
                                  std::to_string(q.Integer(1)) + " refers to a missing row of " +
                                  q.Text(2));
      }
    }
    {
      Query q(Sql(kReferencedImages), "checking image files");
      while (q.Step()) {
        const std::string hash = q.Text(0);
        ++report.images_checked;
        if (!images_.IsIntact(hash)) {
          report.problems.push_back("image " + hash + " is referenced but its file " +
                                    images_.FileOf(hash).string() + " is missing or damaged");
        }
      }
    }
    report.ok = report.problems.empty();
    return report;
  }

  void Backup(const std::filesystem::path& destination) override {
    Require(!std::filesystem::exists(destination),
            "backup destination '" + destination.string() +
                "' already exists: choose a new file name (backups never overwrite)");
    const auto parent =
        destination.parent_path().empty() ? std::filesystem::path(".") : destination.parent_path();
    if (!std::filesystem::is_directory(parent)) {
      throw EnvironmentError(EnvironmentKind::kFileSystem,
                             "backup directory '" + parent.string() + "' does not exist");
    }
    std::lock_guard lock(mutex_);
    const std::filesystem::path partial =
        destination.string() + ".partial-" + std::to_string(::getpid());
    std::vector<std::string> hashes;
    {
      ReadTransaction snapshot(db(), depth_, "backing up");
      {
        Query q(Sql("SELECT hash FROM images"), "backing up");
        while (q.Step()) hashes.push_back(q.Text(0));
      }
      sqlite::Connection target;
      target.Open("file:" + PercentEncodePath(std::filesystem::absolute(partial).string()),
                  SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, partial.string());
      sqlite3_backup* backup = sqlite3_backup_init(target.get(), "main", db(), "main");
      if (backup == nullptr)
        sqlite::ThrowError(target.get(), sqlite3_errcode(target.get()), "backing up");
      const int step = sqlite3_backup_step(backup, -1);
      const int finish = sqlite3_backup_finish(backup);
      if (step != SQLITE_DONE || finish != SQLITE_OK) {
        std::error_code ignored;
        std::filesystem::remove(partial, ignored);
        sqlite::ThrowError(target.get(), step != SQLITE_DONE ? step : finish,
                           "backing up to '" + destination.string() + "'");
      }
    }
    SyncPath(partial, false);
    std::error_code error;
    std::filesystem::rename(partial, destination, error);
    if (error) {
      throw EnvironmentError(
          EnvironmentKind::kFileSystem,
          "cannot rename the backup to '" + destination.string() + "': " + error.message());
    }
    SyncPath(parent, true);
    const ImageDirectory target_images(DefaultImageDirectory(destination));
    for (const auto& hash : hashes) {
      std::vector<std::uint8_t> bytes;
      try {
        bytes = images_.Read(hash);
      } catch (const EnvironmentError&) {
        continue;  // unreferenced or missing; `db check` reports missing referenced images
      }
      target_images.Write(bytes);
    }
  }

 private:
  static constexpr const char* kMapColumns =
      "SELECT id, workstation_id, kind, cad_model_id, name, created_utc, status, view_count, "
      "accepted_view_count, rms_translation_mm, rms_rotation_deg, max_spread_translation_mm, "
      "max_spread_rotation_deg, method, reference_marker_id";
  static constexpr const char* kJobColumns =
      "SELECT id, workstation_id, map_id, robot_id, kind, started_utc, finished_utc, status, "
      "message FROM jobs";
  static constexpr const char* kUnreferencedImage =
      "NOT EXISTS (SELECT 1 FROM map_observations WHERE image = images.hash) "
      "AND NOT EXISTS (SELECT 1 FROM map_observations WHERE right_image = images.hash) "
      "AND NOT EXISTS (SELECT 1 FROM stereo_calibration_views WHERE left_image = images.hash) "
      "AND NOT EXISTS (SELECT 1 FROM stereo_calibration_views WHERE right_image = images.hash) "
      "AND NOT EXISTS (SELECT 1 FROM hand_eye_views WHERE image = images.hash)";
  static constexpr const char* kReferencedImages =
      "SELECT image FROM map_observations WHERE image IS NOT NULL "
      "UNION SELECT right_image FROM map_observations WHERE right_image IS NOT NULL "
      "UNION SELECT left_image FROM stereo_calibration_views WHERE left_image IS NOT NULL "
      "UNION SELECT right_image FROM stereo_calibration_views WHERE right_image IS NOT NULL "
      "UNION SELECT image FROM hand_eye_views WHERE image IS NOT NULL";

  sqlite3* db() const { return connection_.get(); }
  sqlite::Statement& Sql(std::string_view sql) { return statements_->Get(sql); }

  template <typename... Args>
  std::int64_t Count(sqlite::Statement& statement, const Args&... args) {
    Query q(statement, "counting", args...);
    return q.Step() ? q.Integer(0) : 0;
  }
  std::int64_t Pragma(const char* sql) { return Count(Sql(sql)); }

  static std::optional<std::string> OptionalText(const std::string& text) {
    return text.empty() ? std::nullopt : std::optional<std::string>(text);
  }

  void RequireImageKnown(const std::string& field, const ImageHash& hash) {
    if (hash.empty()) return;
    Require(Count(Sql("SELECT count(*) FROM images WHERE hash = ?"), hash) == 1,
            field + " = '" + hash +
                "': no such image in the store (store it with PutImage "
                "before saving what refers to it)");
  }

  static WorkstationRecord ReadWorkstation(const Query& q) {
    return WorkstationRecord{q.IdColumn<WorkstationTag>(0), q.Text(1), q.Text(2),
                             StoredTime(q.Text(3))};
  }
  static CadModelRecord ReadCadModel(const Query& q) {
    return CadModelRecord{q.IdColumn<CadModelTag>(0), q.Text(1), q.Text(2),
                          q.Text(3) == "m" ? LengthUnit::kMetre : LengthUnit::kMillimetre,
                          q.Text(4)};
  }
  static MarkerRecord ReadMarker(const Query& q) {
    return MarkerRecord{q.IdColumn<MarkerTag>(0), q.Text(1), q.Integer(2), q.Real(3)};
  }
  static void ReadMapColumns(const Query& q, MapRecord& map) {
    map.id = q.IdColumn<MapTag>(0);
    map.workstation = q.IdColumn<WorkstationTag>(1);
    map.kind = MapKindFromText(q.Text(2));
    map.object_model = q.IdColumn<CadModelTag>(3);
    map.name = q.Text(4);
    map.created = StoredTime(q.Text(5));
    map.status = MapStatusFromText(q.Text(6));
    map.quality.view_count = static_cast<int>(q.Integer(7));
    map.quality.accepted_view_count = static_cast<int>(q.Integer(8));
    map.quality.rms_translation_mm = q.Real(9);
    map.quality.rms_rotation_deg = q.Real(10);
    map.quality.max_spread_translation_mm = q.Real(11);
    map.quality.max_spread_rotation_deg = q.Real(12);
    map.method = RelationMethodFromText(q.Text(13));
    map.reference_marker = q.IdColumn<MarkerTag>(14);
  }
  static JobRecord ReadJob(const Query& q) {
    JobRecord job;
    job.id = q.IdColumn<JobTag>(0);
    job.workstation = q.IdColumn<WorkstationTag>(1);
    job.map = q.IdColumn<MapTag>(2);
    job.robot = q.IdColumn<RobotTag>(3);
    job.kind = q.Text(4);
    job.started = StoredTime(q.Text(5));
    if (!q.IsNull(6)) job.finished = StoredTime(q.Text(6));
    job.status = JobStatusFromText(q.Text(7));
    job.message = q.Text(8);
    return job;
  }

  std::optional<StereoCalibrationRecord> ReadStereoCalibration(StereoCalibrationId id) {
    StereoCalibrationRecord record;
    {
      Query q(Sql("SELECT id, rig_id, created_utc, is_active, rms_px, epipolar_rms_px, "
                  "left_camera, right_camera, right_from_left, notes FROM stereo_calibrations "
                  "WHERE id = ?"),
              "reading a stereo calibration", id);
      if (!q.Step()) return std::nullopt;
      record.id = q.IdColumn<StereoCalibrationTag>(0);
      record.rig = q.IdColumn<CameraRigTag>(1);
      record.created = StoredTime(q.Text(2));
      record.active = q.Integer(3) != 0;
      record.rms_px = q.Real(4);
      record.epipolar_rms_px = q.Real(5);
      record.left = CameraFromJson(q.Text(6), "stereo_calibrations.left_camera");
      record.right = CameraFromJson(q.Text(7), "stereo_calibrations.right_camera");
      record.right_from_left = DecodePose(q.BlobView(8), Frame::RightCamera(), Frame::Camera(),
                                          "stereo_calibrations.right_from_left");
      record.notes = q.Text(9);
    }
    Query q(Sql("SELECT view_index, left_image, right_image, rms_px, accepted, "
                "rejection_reason FROM stereo_calibration_views WHERE calibration_id = ? "
                "ORDER BY view_index"),
            "reading a stereo calibration's views", id);
    while (q.Step()) {
      record.views.push_back(StereoViewRecord{static_cast<int>(q.Integer(0)), q.Text(1), q.Text(2),
                                              q.Real(3), q.Integer(4) != 0, q.Text(5)});
    }
    return record;
  }

  std::optional<HandEyeCalibrationRecord> ReadHandEye(HandEyeCalibrationId id) {
    HandEyeCalibrationRecord record;
    {
      Query q(Sql("SELECT id, robot_id, rig_id, created_utc, is_active, method, "
                  "translation_rms_mm, rotation_rms_deg, flange_from_camera, kinematics "
                  "FROM hand_eye_calibrations WHERE id = ?"),
              "reading a hand-eye calibration", id);
      if (!q.Step()) return std::nullopt;
      record.id = q.IdColumn<HandEyeCalibrationTag>(0);
      record.robot = q.IdColumn<RobotTag>(1);
      record.rig = q.IdColumn<CameraRigTag>(2);
      record.created = StoredTime(q.Text(3));
      record.active = q.Integer(4) != 0;
      record.method = q.Text(5);
      record.translation_rms_mm = q.Real(6);
      record.rotation_rms_deg = q.Real(7);
      record.flange_from_camera = DecodePose(q.BlobView(8), Frame::Flange(), Frame::Camera(),
                                             "hand_eye_calibrations.flange_from_camera");
      record.kinematics_json = q.Text(9);
    }
    Query q(Sql("SELECT view_index, base_from_flange, camera_from_plate, image, accepted, "
                "rejection_reason FROM hand_eye_views WHERE calibration_id = ? "
                "ORDER BY view_index"),
            "reading a hand-eye calibration's views", id);
    while (q.Step()) {
      record.views.push_back(
          HandEyeViewRecord{static_cast<int>(q.Integer(0)),
                            DecodePose(q.BlobView(1), Frame::Base(), Frame::Flange(),
                                       "hand_eye_views.base_from_flange"),
                            DecodePose(q.BlobView(2), Frame::Camera(), Frame::Plate(),
                                       "hand_eye_views.camera_from_plate"),
                            q.Text(3), q.Integer(4) != 0, q.Text(5)});
    }
    return record;
  }

  void Open(const SqliteStoreOptions& options) {
    const std::string display = path_.string();
    const auto parent = std::filesystem::absolute(path_).parent_path();
    if (!std::filesystem::is_directory(parent)) {
      throw EnvironmentError(EnvironmentKind::kFileSystem,
                             "the directory '" + parent.string() + "' of the database '" + display +
                                 "' does not exist: create it or choose another path");
    }
    const bool existed = std::filesystem::exists(path_);
    if (!existed && (!options.create_if_missing || options.read_only)) {
      throw EnvironmentError(EnvironmentKind::kFileSystem,
                             "there is no database at '" + display + "': check the path");
    }
    if (existed && !std::filesystem::is_regular_file(path_)) {
      throw EnvironmentError(EnvironmentKind::kFileSystem,
                             "'" + display + "' is not a regular file");
    }
    const std::string uri = "file:" + PercentEncodePath(std::filesystem::absolute(path_).string()) +
                            (options.read_only ? "?mode=ro" : "");
    const int flags =
        options.read_only ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;
    connection_.Open(uri, flags, display);
    if (!options.read_only && sqlite3_db_readonly(db(), "main") == 1) {
      // SQLite falls back to read-only when the OS refuses writing (permissions, read-only
      // mount); say so now instead of failing at the first write.
      throw EnvironmentError(EnvironmentKind::kFileSystem,
                             "the database '" + display +
                                 "' can only be opened read-only (file permissions or a "
                                 "read-only file system); open it read-only or fix access");
    }
    statements_ = std::make_unique<sqlite::StatementCache>(db());
    sqlite3_busy_timeout(db(), options.busy_timeout_ms);

    // Nothing is written before the file is known to be ours, current and intact.
    const std::string opening = "opening '" + display + "'";
    const auto version = sqlite::QueryInteger(db(), "PRAGMA user_version", opening);
    const auto application = sqlite::QueryInteger(db(), "PRAGMA application_id", opening);
    if (application != 0 && application != kApplicationId) {
      throw EnvironmentError(EnvironmentKind::kDatabase,
                             "'" + display +
                                 "' is an SQLite database of another program "
                                 "(application_id " +
                                 std::to_string(application) + "); it was left untouched");
    }
    if (version > kSchemaVersion) {
      throw EnvironmentError(
          EnvironmentKind::kDatabase,
          "the database '" + display + "' has schema version " + std::to_string(version) +
              ", newer than this program understands (" + std::to_string(kSchemaVersion) +
              "); it was left untouched: use a newer Waymark or open another database");
    }
    if (existed && options.quick_check_on_open) {
      const auto lines = sqlite::QueryTextColumn(db(), "PRAGMA quick_check", opening);
      if (lines.size() != 1 || lines.front() != "ok") {
        std::string detail;
        for (std::size_t i = 0; i < lines.size() && i < 3; ++i)
          detail += (i ? "; " : "") + lines[i];
        throw EnvironmentError(EnvironmentKind::kDatabase,
                               "the database '" + display + "' is damaged (quick_check: " + detail +
                                   "); it was left untouched: restore it from a backup");
      }
    }
    sqlite::Execute(db(), "PRAGMA foreign_keys = ON", opening);
    if (options.read_only) {
      if (version < kSchemaVersion) {
        throw EnvironmentError(EnvironmentKind::kDatabase,
                               "the read-only database '" + display + "' has schema version " +
                                   std::to_string(version) + " (this program needs " +
                                   std::to_string(kSchemaVersion) +
                                   "); open it writable once to migrate it");
      }
      return;
    }
    const auto mode = sqlite::QueryTextColumn(db(), "PRAGMA journal_mode = WAL", opening);
    if (mode.empty() || mode.front() != "wal") {
      throw EnvironmentError(EnvironmentKind::kDatabase,
                             "cannot switch '" + display + "' to write-ahead logging (got '" +
                                 (mode.empty() ? std::string() : mode.front()) + "')");
    }
    sqlite::Execute(db(), "PRAGMA synchronous = FULL", opening);
    if (options.max_page_count > 0) {
      sqlite::QueryInteger(
          db(), ("PRAGMA max_page_count = " + std::to_string(options.max_page_count)).c_str(),
          opening);
    }
    sqlite::RunMigrations(db(), sqlite::SchemaMigrations(), display);
  }

  std::filesystem::path path_;
  ImageDirectory images_;
  sqlite::Connection connection_;
  std::unique_ptr<sqlite::StatementCache> statements_;
  std::recursive_mutex mutex_;
  int depth_ = 0;  // open transactions on this connection (0 = none)
};

}  // namespace

std::vector<std::string> SqliteStoreOptions::Validate() const {
  std::vector<std::string> problems;
  if (busy_timeout_ms < 0) {
    problems.push_back("busy_timeout_ms = " + std::to_string(busy_timeout_ms) + ": must be >= 0");
  }
  if (max_page_count < 0) {
    problems.push_back("max_page_count = " + std::to_string(max_page_count) +
                       ": must be >= 0 (0 = no limit)");
  }
  return problems;
}

std::unique_ptr<Store> OpenSqliteStore(const std::filesystem::path& database_path,
                                       const SqliteStoreOptions& options) {
  Require(!database_path.empty(), "database path is empty");
  ThrowIfProblems("invalid store options", options.Validate());
  return std::make_unique<SqliteStore>(database_path, options);
}

std::filesystem::path DefaultImageDirectory(const std::filesystem::path& database_path) {
  return database_path.parent_path() / (database_path.filename().string() + ".images");
}

std::filesystem::path DefaultDatabasePath() {
  const char* xdg = std::getenv("XDG_DATA_HOME");
  if (xdg != nullptr && std::filesystem::path(xdg).is_absolute()) {
    return std::filesystem::path(xdg) / "waymark" / "waymark.db";
  }
  const char* home = std::getenv("HOME");
  if (home == nullptr || *home == '\0') {
    throw EnvironmentError(EnvironmentKind::kFileSystem,
                           "neither XDG_DATA_HOME nor HOME is set: pass the database with --db");
  }
  return std::filesystem::path(home) / ".local" / "share" / "waymark" / "waymark.db";
}

}  // namespace waymark::store

namespace waymark::store {

std::string CheckReport::Summary() const {
  if (ok) {
    return "ok (integrity, foreign keys and " + std::to_string(images_checked) +
           " referenced image files)";
  }
  std::string text = std::to_string(problems.size()) + " problem(s):";
  for (const auto& problem : problems) text += "\n  " + problem;
  return text;
}

}  // namespace waymark::store

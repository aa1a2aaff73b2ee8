// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// engine/store: everything a technician produced — calibrations, maps and the observations
// behind them, job logs — kept in one database, never lost or half-written.
//
// Store is the interface in domain terms; OpenSqliteStore() (sqlite_store.h) returns the SQLite
// implementation. Every write is one transaction: it is visible completely or not at all.
// Atomically() groups several calls into one transaction. Images are files next to the
// database, named by content hash (docs/store.md).
//
// Failures: std::invalid_argument for bad records (the message names the field) and unknown
// ids; EnvironmentError(kDatabase) for a locked, damaged or newer database;
// EnvironmentError(kFileSystem) for a full disk, a read-only file or a missing directory.
// Units as in records.h.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "engine/store/records.h"

namespace waymark::store {

struct StoreInfo {
  std::filesystem::path database_path;
  std::filesystem::path image_directory;
  int schema_version = 0;
  std::string sqlite_version;
  std::string journal_mode;  // "wal"
  std::int64_t page_size = 0;
  std::int64_t page_count = 0;
  std::int64_t workstations = 0;
  std::int64_t maps = 0;
  std::int64_t observations = 0;
  std::int64_t stereo_calibrations = 0;
  std::int64_t hand_eye_calibrations = 0;
  std::int64_t jobs = 0;
  std::int64_t job_steps = 0;
  std::int64_t images = 0;
  std::int64_t image_bytes = 0;
};

struct CheckReport {
  bool ok = true;
  std::vector<std::string> problems;  // integrity_check lines, foreign-key violations, images
  std::int64_t images_checked = 0;
  std::string Summary() const;
};

struct ImageGcReport {
  std::int64_t rows_removed = 0;   // unreferenced image records deleted
  std::int64_t files_removed = 0;  // files deleted (unreferenced or without a record)
  std::int64_t bytes_removed = 0;
};

struct JobQuery {
  std::optional<WorkstationId> workstation;  // only jobs at this workstation
  int limit = 0;                             // 0 = all; newest first
};

class Store {
 public:
  virtual ~Store() = default;

  // Runs `work` in one transaction: every store call inside commits together or not at all.
  // An exception from `work` rolls everything back and propagates.
  virtual void Atomically(const std::function<void()>& work) = 0;

  // Workstations. Deleting one removes its archived maps (with their markers and observations)
  // and is refused (std::invalid_argument) while it has an active map or a job log.
  virtual WorkstationId AddWorkstation(const WorkstationRecord& record) = 0;
  virtual std::optional<WorkstationRecord> Workstation(WorkstationId id) = 0;
  virtual std::optional<WorkstationRecord> WorkstationByName(const std::string& name) = 0;
  virtual std::vector<WorkstationRecord> Workstations() = 0;
  virtual void DeleteWorkstation(WorkstationId id) = 0;

  virtual CadModelId AddCadModel(const CadModelRecord& record) = 0;
  virtual std::optional<CadModelRecord> CadModel(CadModelId id) = 0;
  virtual std::optional<CadModelRecord> CadModelByHash(const std::string& content_hash) = 0;

  virtual MarkerId AddMarker(const MarkerRecord& record) = 0;
  virtual std::optional<MarkerRecord> Marker(MarkerId id) = 0;
  virtual std::optional<MarkerRecord> MarkerByCode(const std::string& type, std::int64_t code) = 0;
  virtual std::vector<MarkerRecord> Markers() = 0;

  virtual RobotId AddRobot(const RobotRecord& record) = 0;
  virtual std::optional<RobotRecord> Robot(RobotId id) = 0;
  virtual std::optional<RobotRecord> RobotBySerial(const std::string& serial) = 0;
  virtual CameraRigId AddCameraRig(const CameraRigRecord& record) = 0;
  virtual std::optional<CameraRigRecord> CameraRig(CameraRigId id) = 0;
  virtual std::optional<CameraRigRecord> CameraRigBySerial(const std::string& serial) = 0;
  // Every robot and camera rig, in the order they were added (the calibration history's keys).
  virtual std::vector<RobotRecord> Robots() = 0;
  virtual std::vector<CameraRigRecord> CameraRigs() = 0;

  // Stereo calibrations: every one is kept. Saving with `activate` (or activating later) makes
  // it the rig's only active calibration in the same transaction that deactivates the previous.
  virtual StereoCalibrationId SaveStereoCalibration(const StereoCalibrationRecord& record,
                                                    bool activate) = 0;
  virtual void ActivateStereoCalibration(StereoCalibrationId id) = 0;
  virtual std::optional<StereoCalibrationRecord> StereoCalibration(StereoCalibrationId id) = 0;
  virtual std::optional<StereoCalibrationRecord> ActiveStereoCalibration(CameraRigId rig) = 0;
  // Newest first.
  virtual std::vector<StereoCalibrationRecord> StereoCalibrationHistory(CameraRigId rig) = 0;

  // Hand-eye calibrations, per (robot, rig) pair, same rules as stereo.
  virtual HandEyeCalibrationId SaveHandEyeCalibration(const HandEyeCalibrationRecord& record,
                                                      bool activate) = 0;
  virtual void ActivateHandEyeCalibration(HandEyeCalibrationId id) = 0;
  virtual std::optional<HandEyeCalibrationRecord> HandEyeCalibration(HandEyeCalibrationId id) = 0;
  virtual std::optional<HandEyeCalibrationRecord> ActiveHandEye(RobotId robot, CameraRigId rig) = 0;
  virtual std::vector<HandEyeCalibrationRecord> HandEyeHistory(RobotId robot, CameraRigId rig) = 0;

  // Maps with their marker relations and every observation, saved in one transaction.
  virtual MapId SaveMap(const MapRecord& record) = 0;
  virtual std::optional<MapRecord> Map(MapId id) = 0;
  // Newest first.
  virtual std::vector<MapSummary> MapsOf(WorkstationId workstation) = 0;
  virtual void SetMapStatus(MapId id, MapStatus status) = 0;
  // Removes the map, its markers and observations; refused while a job log refers to it.
  virtual void DeleteMap(MapId id) = 0;

  // Jobs and their per-support-point logs.
  virtual JobId StartJob(const JobRecord& record) = 0;
  virtual void AppendJobStep(JobId job, const JobStepRecord& step) = 0;
  virtual void FinishJob(JobId job, JobStatus status, const std::string& message) = 0;
  virtual std::optional<JobRecord> Job(JobId id) = 0;
  virtual std::vector<JobRecord> Jobs(const JobQuery& query) = 0;
  virtual std::vector<JobStepRecord> JobSteps(JobId job) = 0;

  // Images: written atomically (temp file, fsync, rename, fsync of the directory) and
  // recorded before PutImage returns; identical bytes give the same hash and one file.
  virtual ImageHash PutImage(std::span<const std::uint8_t> bytes) = 0;
  // Throws EnvironmentError(kFileSystem) when the file is missing or its content does not
  // match its hash; std::invalid_argument for an unknown hash.
  virtual std::vector<std::uint8_t> ReadImage(const ImageHash& hash) = 0;
  // The explicit garbage collection: removes image records no map or calibration refers to and
  // that are older than `min_age`, and files in the image directory that have no record.
  virtual ImageGcReport CollectImageGarbage(std::chrono::seconds min_age) = 0;

  // Maintenance.
  virtual StoreInfo Info() = 0;
  // integrity_check, foreign_key_check, and every referenced image file present and intact.
  virtual CheckReport Check() = 0;
  // Online backup (SQLite backup API) to a new file `destination`, plus the referenced images
  // into its image directory. Refuses to overwrite an existing file.
  virtual void Backup(const std::filesystem::path& destination) = 0;
};

// The default database location: $XDG_DATA_HOME/waymark/waymark.db when XDG_DATA_HOME is an
// absolute path, else $HOME/.local/share/waymark/waymark.db. Throws EnvironmentError when
// neither variable is usable.
std::filesystem::path DefaultDatabasePath();  // defined in sqlite_store.cc

}  // namespace waymark::store

// SPDX-License-Identifier: GPL-3.0-or-later
// Schema migrations of the store. The tables are described column by column in docs/store.md;
// change both together. A released migration is never edited: add a new one.
#include <sqlite3.h>

#include <array>
#include <string>

#include "engine/core/errors.h"
#include "engine/core/log.h"
#include "engine/store/migrations_impl.h"
#include "engine/store/sqlite_impl.h"

namespace waymark::store::sqlite {
namespace {

// Schema v1. Poses are 96-byte BLOBs: the top three rows of the 4x4 target_from_source matrix,
// row-major, as little-endian IEEE-754 doubles, translation in metres (docs/store.md).
constexpr std::string_view kSchemaV1 = R"sql(
PRAGMA application_id = 1465470283;
CREATE TABLE workstations (
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL UNIQUE CHECK (length(name) > 0),
  description TEXT NOT NULL DEFAULT '',
  created_utc TEXT NOT NULL
);
CREATE TABLE cad_models (
  id INTEGER PRIMARY KEY,
  content_hash TEXT NOT NULL UNIQUE CHECK (length(content_hash) = 64),
  file_name TEXT NOT NULL,
  units TEXT NOT NULL CHECK (units IN ('mm', 'm')),
  name TEXT NOT NULL
);
CREATE TABLE markers (
  id INTEGER PRIMARY KEY,
  type TEXT NOT NULL CHECK (length(type) > 0),
  code INTEGER NOT NULL,
  size_mm REAL NOT NULL CHECK (size_mm > 0),
  UNIQUE (type, code)
);
CREATE TABLE robots (
  id INTEGER PRIMARY KEY,
  serial TEXT NOT NULL UNIQUE CHECK (length(serial) > 0),
  model TEXT NOT NULL
);
CREATE TABLE camera_rigs (
  id INTEGER PRIMARY KEY,
  serial TEXT NOT NULL UNIQUE CHECK (length(serial) > 0),
  left_camera_serial TEXT NOT NULL,
  right_camera_serial TEXT NOT NULL
);
CREATE TABLE images (
  hash TEXT PRIMARY KEY CHECK (length(hash) = 64),
  byte_size INTEGER NOT NULL,
  created_utc TEXT NOT NULL
) WITHOUT ROWID;

CREATE TABLE stereo_calibrations (
  id INTEGER PRIMARY KEY,
  rig_id INTEGER NOT NULL REFERENCES camera_rigs(id) ON DELETE RESTRICT,
  created_utc TEXT NOT NULL,
  is_active INTEGER NOT NULL DEFAULT 0 CHECK (is_active IN (0, 1)),
  rms_px REAL NOT NULL,
  epipolar_rms_px REAL NOT NULL,
  view_count INTEGER NOT NULL,
  image_width_px INTEGER NOT NULL,
  image_height_px INTEGER NOT NULL,
  left_camera TEXT NOT NULL,
  right_camera TEXT NOT NULL,
  right_from_left BLOB NOT NULL CHECK (length(right_from_left) = 96),
  notes TEXT NOT NULL DEFAULT ''
);
CREATE UNIQUE INDEX stereo_calibrations_one_active ON stereo_calibrations(rig_id)
  WHERE is_active = 1;
CREATE INDEX stereo_calibrations_by_rig ON stereo_calibrations(rig_id, created_utc);
CREATE TABLE stereo_calibration_views (
  calibration_id INTEGER NOT NULL REFERENCES stereo_calibrations(id) ON DELETE CASCADE,
  view_index INTEGER NOT NULL,
  left_image TEXT REFERENCES images(hash) ON DELETE RESTRICT,
  right_image TEXT REFERENCES images(hash) ON DELETE RESTRICT,
  rms_px REAL NOT NULL,
  accepted INTEGER NOT NULL CHECK (accepted IN (0, 1)),
  rejection_reason TEXT NOT NULL DEFAULT '',
  PRIMARY KEY (calibration_id, view_index)
) WITHOUT ROWID;
CREATE INDEX stereo_views_by_left_image ON stereo_calibration_views(left_image);
CREATE INDEX stereo_views_by_right_image ON stereo_calibration_views(right_image);

CREATE TABLE hand_eye_calibrations (
  id INTEGER PRIMARY KEY,
  robot_id INTEGER NOT NULL REFERENCES robots(id) ON DELETE RESTRICT,
  rig_id INTEGER NOT NULL REFERENCES camera_rigs(id) ON DELETE RESTRICT,
  created_utc TEXT NOT NULL,
  is_active INTEGER NOT NULL DEFAULT 0 CHECK (is_active IN (0, 1)),
  method TEXT NOT NULL,
  translation_rms_mm REAL NOT NULL,
  rotation_rms_deg REAL NOT NULL,
  view_count INTEGER NOT NULL,
  flange_from_camera BLOB NOT NULL CHECK (length(flange_from_camera) = 96)
);
CREATE UNIQUE INDEX hand_eye_one_active ON hand_eye_calibrations(robot_id, rig_id)
  WHERE is_active = 1;
CREATE INDEX hand_eye_by_pair ON hand_eye_calibrations(robot_id, rig_id, created_utc);
CREATE TABLE hand_eye_views (
  calibration_id INTEGER NOT NULL REFERENCES hand_eye_calibrations(id) ON DELETE CASCADE,
  view_index INTEGER NOT NULL,
  base_from_flange BLOB NOT NULL CHECK (length(base_from_flange) = 96),
  camera_from_plate BLOB NOT NULL CHECK (length(camera_from_plate) = 96),
  image TEXT REFERENCES images(hash) ON DELETE RESTRICT,
  accepted INTEGER NOT NULL CHECK (accepted IN (0, 1)),
  rejection_reason TEXT NOT NULL DEFAULT '',
  PRIMARY KEY (calibration_id, view_index)
) WITHOUT ROWID;
CREATE INDEX hand_eye_views_by_image ON hand_eye_views(image);

CREATE TABLE maps (
  id INTEGER PRIMARY KEY,
  workstation_id INTEGER NOT NULL REFERENCES workstations(id) ON DELETE CASCADE,
  kind TEXT NOT NULL CHECK (kind IN ('M2O', 'M2M')),
  cad_model_id INTEGER REFERENCES cad_models(id) ON DELETE RESTRICT,
  name TEXT NOT NULL CHECK (length(name) > 0),
  created_utc TEXT NOT NULL,
  status TEXT NOT NULL CHECK (status IN ('active', 'archived')),
  view_count INTEGER NOT NULL,
  accepted_view_count INTEGER NOT NULL,
  rms_translation_mm REAL NOT NULL,
  rms_rotation_deg REAL NOT NULL,
  max_spread_translation_mm REAL NOT NULL,
  max_spread_rotation_deg REAL NOT NULL,
  CHECK ((kind = 'M2O') = (cad_model_id IS NOT NULL))
);
CREATE INDEX maps_by_workstation ON maps(workstation_id, created_utc);
CREATE TABLE map_markers (
  map_id INTEGER NOT NULL REFERENCES maps(id) ON DELETE CASCADE,
  marker_id INTEGER NOT NULL REFERENCES markers(id) ON DELETE RESTRICT,
  marker_from_object BLOB NOT NULL CHECK (length(marker_from_object) = 96),
  spread_translation_mm REAL NOT NULL,
  spread_rotation_deg REAL NOT NULL,
  observation_count INTEGER NOT NULL,
  PRIMARY KEY (map_id, marker_id)
) WITHOUT ROWID;
CREATE TABLE map_observations (
  id INTEGER PRIMARY KEY,
  map_id INTEGER NOT NULL REFERENCES maps(id) ON DELETE CASCADE,
  view_index INTEGER NOT NULL,
  marker_id INTEGER REFERENCES markers(id) ON DELETE RESTRICT,
  camera_from_target BLOB NOT NULL CHECK (length(camera_from_target) = 96),
  accepted INTEGER NOT NULL CHECK (accepted IN (0, 1)),
  rejection_reason TEXT NOT NULL DEFAULT '',
  image TEXT REFERENCES images(hash) ON DELETE RESTRICT
);
CREATE INDEX map_observations_by_map ON map_observations(map_id, id);
CREATE INDEX map_observations_by_image ON map_observations(image);

CREATE TABLE jobs (
  id INTEGER PRIMARY KEY,
  workstation_id INTEGER NOT NULL REFERENCES workstations(id) ON DELETE RESTRICT,
  map_id INTEGER REFERENCES maps(id) ON DELETE RESTRICT,
  robot_id INTEGER REFERENCES robots(id) ON DELETE RESTRICT,
  kind TEXT NOT NULL,
  started_utc TEXT NOT NULL,
  finished_utc TEXT,
  status TEXT NOT NULL CHECK (status IN ('running', 'succeeded', 'failed', 'cancelled')),
  message TEXT NOT NULL DEFAULT ''
);
CREATE INDEX jobs_by_started ON jobs(started_utc);
CREATE INDEX jobs_by_workstation ON jobs(workstation_id, started_utc);
CREATE INDEX jobs_by_map ON jobs(map_id);
CREATE TABLE job_steps (
  job_id INTEGER NOT NULL REFERENCES jobs(id) ON DELETE CASCADE,
  step_index INTEGER NOT NULL,
  support_point INTEGER NOT NULL,
  object_from_support BLOB NOT NULL CHECK (length(object_from_support) = 96),
  base_from_object_detected BLOB NOT NULL CHECK (length(base_from_object_detected) = 96),
  base_from_flange_commanded BLOB NOT NULL CHECK (length(base_from_flange_commanded) = 96),
  detection_ms REAL NOT NULL,
  motion_ms REAL NOT NULL,
  time_utc TEXT NOT NULL,
  PRIMARY KEY (job_id, step_index)
) WITHOUT ROWID;
)sql";

// Schema v2 (issue 14): what a marker map needs to be read back as it was built. The map's
// method and M2M frame (reference marker or virtual frame markers); per relation its method
// (one relation per marker and method: the view mean kept beside the joint estimate), its 6x6
// covariance (288-byte BLOB: 36 little-endian doubles, row-major; NULL = not recorded), the
// views behind it and the largest deviation; per observation its grab, the rule id behind the
// decision, the technician's note and the right image. map_markers gets a new primary key, so
// it is rebuilt (nothing refers to it); existing relations become view-mean without covariance.
constexpr std::string_view kSchemaV2 = R"sql(
ALTER TABLE maps ADD COLUMN method TEXT NOT NULL DEFAULT 'view-mean'
  CHECK (method IN ('view-mean', 'joint'));
ALTER TABLE maps ADD COLUMN reference_marker_id INTEGER REFERENCES markers(id) ON DELETE RESTRICT;
CREATE TABLE map_frame_markers (
  map_id INTEGER NOT NULL REFERENCES maps(id) ON DELETE CASCADE,
  position INTEGER NOT NULL,
  marker_id INTEGER NOT NULL REFERENCES markers(id) ON DELETE RESTRICT,
  PRIMARY KEY (map_id, position)
) WITHOUT ROWID;
CREATE TABLE map_markers_v2 (
  map_id INTEGER NOT NULL REFERENCES maps(id) ON DELETE CASCADE,
  marker_id INTEGER NOT NULL REFERENCES markers(id) ON DELETE RESTRICT,
  method TEXT NOT NULL CHECK (method IN ('view-mean', 'joint')),
  marker_from_object BLOB NOT NULL CHECK (length(marker_from_object) = 96),
  covariance BLOB CHECK (covariance IS NULL OR length(covariance) = 288),
  spread_translation_mm REAL NOT NULL,
  spread_rotation_deg REAL NOT NULL,
  max_translation_mm REAL NOT NULL DEFAULT 0,
  max_rotation_deg REAL NOT NULL DEFAULT 0,
  view_count INTEGER NOT NULL DEFAULT 0,
  observation_count INTEGER NOT NULL,
  PRIMARY KEY (map_id, marker_id, method)
) WITHOUT ROWID;
INSERT INTO map_markers_v2(map_id, marker_id, method, marker_from_object, covariance,
                           spread_translation_mm, spread_rotation_deg, observation_count)
  SELECT map_id, marker_id, 'view-mean', marker_from_object, NULL, spread_translation_mm,
         spread_rotation_deg, observation_count FROM map_markers;
DROP TABLE map_markers;
ALTER TABLE map_markers_v2 RENAME TO map_markers;
ALTER TABLE map_observations ADD COLUMN grab_index INTEGER NOT NULL DEFAULT 0;
ALTER TABLE map_observations ADD COLUMN rejection_rule TEXT NOT NULL DEFAULT '';
ALTER TABLE map_observations ADD COLUMN technician_note TEXT NOT NULL DEFAULT '';
ALTER TABLE map_observations ADD COLUMN right_image TEXT REFERENCES images(hash) ON DELETE RESTRICT;
CREATE INDEX map_observations_by_right_image ON map_observations(right_image);
)sql";

// Schema v3: the kinematics a hand-eye calibration belongs to (issue 15, kinematic
// identification): identified DH parameters as JSON text, '' for the nominal kinematics.
constexpr std::string_view kSchemaV3 = R"sql(
ALTER TABLE hand_eye_calibrations ADD COLUMN kinematics TEXT NOT NULL DEFAULT '';
)sql";

constexpr std::array<Migration, 3> kMigrations = {{
    {1, "schema v1: workstations, models, markers, calibrations, maps, jobs, images", kSchemaV1},
    {2,
     "schema v2: map method and M2M frame, relation covariance and method, grab index, "
     "rejection rule, technician note and right image per observation",
     kSchemaV2},
    {3, "schema v3: hand_eye_calibrations.kinematics (identified robot DH, JSON)", kSchemaV3},
}};

}  // namespace

std::span<const Migration> SchemaMigrations() { return kMigrations; }

int RunMigrations(sqlite3* db, std::span<const Migration> migrations,
                  std::string_view display_path) {
  const int latest = migrations.empty() ? 0 : migrations.back().version;
  const auto current =
      static_cast<int>(QueryInteger(db, "PRAGMA user_version", "reading the schema version"));
  if (current > latest) {
    throw EnvironmentError(
        EnvironmentKind::kDatabase,
        "the database '" + std::string(display_path) + "' has schema version " +
            std::to_string(current) + ", newer than this program understands (" +
            std::to_string(latest) +
            "); it was left untouched: use a newer Waymark or open another database");
  }
  int applied = 0;
  int depth = 0;
  for (const Migration& migration : migrations) {
    if (migration.version <= current) continue;
    const std::string context = "migrating '" + std::string(display_path) + "' to schema version " +
                                std::to_string(migration.version);
    Transaction transaction(db, depth, context);
    Execute(db, std::string(migration.sql).c_str(), context);
    Execute(db, ("PRAGMA user_version = " + std::to_string(migration.version)).c_str(), context);
    transaction.Commit();
    LogInfo("store", context + " (" + std::string(migration.title) + ")");
    ++applied;
  }
  return applied;
}

}  // namespace waymark::store::sqlite

// SPDX-License-Identifier: GPL-3.0-or-later
// Numbered migrations: the runner applies each in its own transaction and records it in
// user_version; a failing migration leaves the previous version intact; a newer database is
// refused. The checked-in v1 fixture (tests/store/fixtures/store_v1.sql) must open and read
// back exactly what was written when it was made, now and after every future migration.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <array>
#include <fstream>
#include <random>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/store/migrations_impl.h"
#include "engine/store/sqlite_store.h"
#include "engine/store/store_test_util.h"

namespace waymark::store {
namespace {

using testing::TempDir;

// Content of the v1 fixture. NEVER change this function: the fixture file was generated from it
// (tests/store/make_v1_fixture.sh) and the test compares the two.
struct FixtureImages {
  std::vector<std::vector<std::uint8_t>> bytes;
};
FixtureImages FixtureImageBytes() {
  std::mt19937_64 rng(2026);
  FixtureImages images;
  for (int i = 0; i < 3; ++i) images.bytes.push_back(testing::RandomBytes(rng, 64));
  return images;
}

void WriteFixtureContent(Store& store) {
  std::mt19937_64 rng(1207);
  std::vector<ImageHash> hashes;
  for (const auto& bytes : FixtureImageBytes().bytes) hashes.push_back(store.PutImage(bytes));
  const TimePoint t0(std::chrono::seconds(1'781'000'000));
  const auto setup = testing::AddSampleSetup(store, 3, "fixture station");
  MapRecord map = testing::MakeSampleMap(setup, rng, 3, 12, hashes);
  map.created = t0;
  store.SaveMap(map);
  MapRecord archived = testing::MakeSampleMap(setup, rng, 2, 5);
  archived.created = t0 + std::chrono::hours(1);
  archived.status = MapStatus::kArchived;
  store.SaveMap(archived);
  const auto rig = store.AddCameraRig({CameraRigId(), "RIG-F", "L-F", "R-F"});
  const auto robot = store.AddRobot({RobotId(), "UR-F", "UR10"});
  for (int i = 0; i < 2; ++i) {
    auto stereo = testing::MakeStereoCalibration(rig, rng, 3, t0 + std::chrono::minutes(i));
    stereo.views[0].left_image = hashes[0];
    store.SaveStereoCalibration(stereo, true);
    store.SaveHandEyeCalibration(
        testing::MakeHandEyeCalibration(robot, rig, rng, 3, t0 + std::chrono::minutes(i)), i == 0);
  }
  JobRecord job;
  job.workstation = setup.workstation;
  job.map = MapId(1);
  job.robot = robot;
  job.kind = "pick";
  job.started = t0 + std::chrono::hours(2);
  const JobId job_id = store.StartJob(job);
  for (int i = 0; i < 3; ++i) {
    JobStepRecord step;
    step.step_index = i;
    step.support_point = i;
    step.object_from_support = testing::RandomPose(rng, Frame::Object());
    step.base_from_object_detected = testing::RandomPose(rng, Frame::Base(), Frame::Object());
    step.base_from_flange_commanded = testing::RandomPose(rng, Frame::Base(), Frame::Flange());
    step.detection_ms = 100.0 + i;
    step.motion_ms = 800.0 + i;
    step.time = job.started + std::chrono::seconds(i);
    store.AppendJobStep(job_id, step);
  }
}

std::string ReadText(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

void ExpectSameContent(Store& expected, Store& actual) {
  const auto stations = expected.Workstations();
  ASSERT_EQ(stations.size(), actual.Workstations().size());
  for (const auto& station : stations) {
    const auto other = actual.Workstation(station.id);
    ASSERT_TRUE(other);
    EXPECT_EQ(station.name, other->name);
    const auto maps = expected.MapsOf(station.id);
    ASSERT_EQ(maps.size(), actual.MapsOf(station.id).size());
    for (const auto& summary : maps) {
      testing::ExpectSameMap(*expected.Map(summary.id), *actual.Map(summary.id));
    }
  }
  const auto rig = expected.CameraRigBySerial("RIG-F");
  const auto robot = expected.RobotBySerial("UR-F");
  ASSERT_TRUE(rig && robot);
  const auto stereo = expected.StereoCalibrationHistory(rig->id);
  const auto stereo_actual = actual.StereoCalibrationHistory(rig->id);
  ASSERT_EQ(stereo.size(), stereo_actual.size());
  for (std::size_t i = 0; i < stereo.size(); ++i) {
    testing::ExpectSameStereo(stereo[i], stereo_actual[i]);
    EXPECT_EQ(stereo[i].active, stereo_actual[i].active);
  }
  const auto hand_eye = expected.HandEyeHistory(robot->id, rig->id);
  const auto hand_eye_actual = actual.HandEyeHistory(robot->id, rig->id);
  ASSERT_EQ(hand_eye.size(), hand_eye_actual.size());
  for (std::size_t i = 0; i < hand_eye.size(); ++i) {
    testing::ExpectSameHandEye(hand_eye[i], hand_eye_actual[i]);
    EXPECT_EQ(hand_eye[i].active, hand_eye_actual[i].active);
  }
  const auto jobs = expected.Jobs({});
  ASSERT_EQ(jobs.size(), actual.Jobs({}).size());
  for (const auto& job : jobs) {
    const auto steps = expected.JobSteps(job.id);
    const auto steps_actual = actual.JobSteps(job.id);
    ASSERT_EQ(steps.size(), steps_actual.size());
    for (std::size_t i = 0; i < steps.size(); ++i) {
      testing::ExpectSamePose(steps[i].base_from_flange_commanded,
                              steps_actual[i].base_from_flange_commanded, "step");
      EXPECT_EQ(steps[i].time, steps_actual[i].time);
    }
  }
}

TEST(StoreMigration, V1FixtureOpensAndReadsBackItsContent) {
  TempDir dir;
  const auto sql = ReadText(std::filesystem::path(WAYMARK_STORE_FIXTURE_DIR) / "store_v1.sql");
  ASSERT_FALSE(sql.empty()) << "fixture missing";
  std::ofstream(dir / "v1.db").close();
  testing::ExecuteRaw(dir / "v1.db", sql);
  ASSERT_EQ(testing::QueryRawInteger(dir / "v1.db", "PRAGMA user_version"), 1);

  auto migrated = OpenSqliteStore(dir / "v1.db");
  EXPECT_EQ(migrated->Info().schema_version, kSchemaVersion);
  // The .sql dump carries the image records, not the files: put the same bytes back.
  for (const auto& bytes : FixtureImageBytes().bytes) migrated->PutImage(bytes);
  const CheckReport report = migrated->Check();
  EXPECT_TRUE(report.ok) << report.Summary();
  EXPECT_EQ(report.images_checked, 3);

  auto fresh = OpenSqliteStore(dir / "fresh.db");
  WriteFixtureContent(*fresh);
  ExpectSameContent(*fresh, *migrated);
  // And the migrated database takes new writes.
  EXPECT_NO_THROW(migrated->AddWorkstation({WorkstationId(), "after migration", "", TimePoint{}}));
}

// Migration 2 (issue 14): the v1 maps read back with the defaults of the new fields (view-mean
// relations without covariance, grab 0, no rule, note or right image), and the migrated
// database keeps a map with every new field bit for bit.
TEST(StoreMigration, V1MapsMigrateToSchema2Defaults) {
  TempDir dir;
  const auto sql = ReadText(std::filesystem::path(WAYMARK_STORE_FIXTURE_DIR) / "store_v1.sql");
  ASSERT_FALSE(sql.empty()) << "fixture missing";
  std::ofstream(dir / "v1.db").close();
  testing::ExecuteRaw(dir / "v1.db", sql);
  const auto v1_relations =
      testing::QueryRawInteger(dir / "v1.db", "SELECT count(*) FROM map_markers");
  ASSERT_GT(v1_relations, 0);

  auto migrated = OpenSqliteStore(dir / "v1.db");
  EXPECT_EQ(testing::QueryRawInteger(dir / "v1.db", "PRAGMA user_version"), kSchemaVersion);
  EXPECT_EQ(testing::QueryRawInteger(dir / "v1.db",
                                     "SELECT count(*) FROM map_markers WHERE "
                                     "method = 'view-mean' AND covariance IS NULL"),
            v1_relations);
  const auto station = migrated->WorkstationByName("fixture station");
  ASSERT_TRUE(station);
  const auto maps = migrated->MapsOf(station->id);
  ASSERT_EQ(maps.size(), 2u);
  for (const MapSummary& summary : maps) {
    const auto map = migrated->Map(summary.id);
    ASSERT_TRUE(map);
    EXPECT_EQ(map->method, RelationMethod::kViewMean);
    EXPECT_FALSE(map->reference_marker.IsValid());
    EXPECT_TRUE(map->virtual_frame_markers.empty());
    for (const MapMarkerRecord& marker : map->markers) {
      EXPECT_EQ(marker.method, RelationMethod::kViewMean);
      EXPECT_FALSE(marker.covariance);
      EXPECT_EQ(marker.view_count, 0);
    }
    for (const MapObservationRecord& observation : map->observations) {
      EXPECT_EQ(observation.grab_index, 0);
      EXPECT_TRUE(observation.rejection_rule.empty());
      EXPECT_TRUE(observation.technician_note.empty());
      EXPECT_TRUE(observation.right_image.empty());
    }
  }
  // New maps with every schema-2 field, in the migrated database.
  std::mt19937_64 rng(5);
  const auto setup = testing::AddSampleSetup(*migrated, 3, "after migration");
  MapRecord map = testing::MakeSampleMap(setup, rng, 3, 30);
  testing::AddSchema2Fields(map, rng);
  testing::ExpectSameMap(map, *migrated->Map(migrated->SaveMap(map)));
}

// Writes the fixture database when WAYMARK_WRITE_V1_FIXTURE names a path (see
// tests/store/make_v1_fixture.sh); does nothing in normal runs.
TEST(StoreMigration, DISABLED_WriteV1Fixture) {
  const char* path = std::getenv("WAYMARK_WRITE_V1_FIXTURE");
  ASSERT_NE(path, nullptr);
  ASSERT_EQ(kSchemaVersion, 1) << "the v1 fixture must be written by a v1 program";
  auto store = OpenSqliteStore(path);
  WriteFixtureContent(*store);
}

// --- the runner, with migrations made up for the test ----------------------------------------

struct RawDatabase {
  explicit RawDatabase(const std::filesystem::path& file) {
    EXPECT_EQ(sqlite3_open(file.c_str(), &db), SQLITE_OK);
  }
  ~RawDatabase() { sqlite3_close(db); }
  std::int64_t Integer(const char* sql) const {
    sqlite3_stmt* statement = nullptr;
    sqlite3_prepare_v2(db, sql, -1, &statement, nullptr);
    const std::int64_t value =
        sqlite3_step(statement) == SQLITE_ROW ? sqlite3_column_int64(statement, 0) : -1;
    sqlite3_finalize(statement);
    return value;
  }
  sqlite3* db = nullptr;
};

constexpr std::array<sqlite::Migration, 3> kTestMigrations = {{
    {1, "a", "CREATE TABLE a(x INTEGER); INSERT INTO a VALUES (1);"},
    {2, "b", "CREATE TABLE b(y TEXT); ALTER TABLE a ADD COLUMN z TEXT DEFAULT 'z';"},
    {3, "c", "CREATE INDEX b_y ON b(y);"},
}};

TEST(StoreMigration, RunnerAppliesEachMigrationOnceAndRecordsIt) {
  TempDir dir;
  RawDatabase raw(dir / "m.db");
  EXPECT_EQ(sqlite::RunMigrations(raw.db, std::span(kTestMigrations).first(1), "m.db"), 1);
  EXPECT_EQ(raw.Integer("PRAGMA user_version"), 1);
  EXPECT_EQ(sqlite::RunMigrations(raw.db, kTestMigrations, "m.db"), 2);
  EXPECT_EQ(raw.Integer("PRAGMA user_version"), 3);
  EXPECT_EQ(raw.Integer("SELECT count(*) FROM a WHERE z = 'z'"), 1);
  EXPECT_EQ(sqlite::RunMigrations(raw.db, kTestMigrations, "m.db"), 0);
}

TEST(StoreMigration, FailingMigrationRollsBackToThePreviousVersion) {
  TempDir dir;
  RawDatabase raw(dir / "m.db");
  constexpr std::array<sqlite::Migration, 2> broken = {{
      {1, "a", "CREATE TABLE a(x INTEGER);"},
      {2, "broken", "CREATE TABLE b(y TEXT); INSERT INTO no_such_table VALUES (1);"},
  }};
  EXPECT_THROW(sqlite::RunMigrations(raw.db, broken, "m.db"), EnvironmentError);
  EXPECT_EQ(raw.Integer("PRAGMA user_version"), 1);
  EXPECT_EQ(raw.Integer("SELECT count(*) FROM sqlite_schema WHERE name = 'b'"), 0);
  EXPECT_EQ(raw.Integer("SELECT count(*) FROM sqlite_schema WHERE name = 'a'"), 1);
}

TEST(StoreMigration, RunnerRefusesANewerDatabase) {
  TempDir dir;
  RawDatabase raw(dir / "m.db");
  sqlite3_exec(raw.db, "PRAGMA user_version = 7", nullptr, nullptr, nullptr);
  try {
    sqlite::RunMigrations(raw.db, kTestMigrations, "m.db");
    FAIL() << "newer database accepted";
  } catch (const EnvironmentError& error) {
    EXPECT_EQ(error.kind(), EnvironmentKind::kDatabase);
    EXPECT_NE(std::string(error.what()).find("schema version 7"), std::string::npos);
  }
  EXPECT_EQ(raw.Integer("PRAGMA user_version"), 7);
}

TEST(StoreMigration, SchemaMigrationsAreNumberedFromOne) {
  const auto migrations = sqlite::SchemaMigrations();
  ASSERT_EQ(static_cast<int>(migrations.size()), kSchemaVersion);
  for (std::size_t i = 0; i < migrations.size(); ++i) {
    EXPECT_EQ(migrations[i].version, static_cast<int>(i) + 1);
  }
}

}  // namespace
}  // namespace waymark::store

// SPDX-License-Identifier: GPL-3.0-or-later
// Round trips of every entity through the SQLite store, history ordering, activation,
// cascades and refusals, images and their garbage collection, groups of changes, backup.
#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "engine/core/errors.h"
#include "engine/store/content_hash.h"
#include "engine/store/sqlite_store.h"
#include "engine/store/store_test_util.h"

namespace waymark::store {
namespace {

using testing::TempDir;

std::string InvalidArgumentMessage(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& error) {
    return error.what();
  }
  return "(no std::invalid_argument thrown)";
}

class StoreTest : public ::testing::Test {
 protected:
  void SetUp() override { store_ = OpenSqliteStore(dir_ / "waymark.db"); }
  TempDir dir_;
  std::unique_ptr<Store> store_;
  std::mt19937_64 rng_{42};
};

TEST_F(StoreTest, NewDatabaseIsAtCurrentSchemaInWalMode) {
  const StoreInfo info = store_->Info();
  EXPECT_EQ(info.schema_version, kSchemaVersion);
  EXPECT_EQ(info.journal_mode, "wal");
  EXPECT_EQ(info.maps, 0);
  EXPECT_EQ(info.image_directory, dir_ / "waymark.db.images");
  EXPECT_EQ(testing::QueryRawInteger(dir_ / "waymark.db", "PRAGMA application_id"), 0x57594D4B);
  EXPECT_TRUE(store_->Check().ok);
}

TEST_F(StoreTest, SmallEntitiesRoundTrip) {
  const TimePoint created(std::chrono::microseconds(1'781'338'021'000'123LL));
  const auto ws = store_->AddWorkstation({WorkstationId(), "station A", "lathe", created});
  const auto ws_back = store_->Workstation(ws);
  ASSERT_TRUE(ws_back);
  EXPECT_EQ(ws_back->id, ws);
  EXPECT_EQ(ws_back->name, "station A");
  EXPECT_EQ(ws_back->description, "lathe");
  EXPECT_EQ(ws_back->created, created);
  EXPECT_EQ(store_->WorkstationByName("station A")->id, ws);
  EXPECT_FALSE(store_->WorkstationByName("station B"));
  EXPECT_EQ(store_->Workstations().size(), 1u);

  const std::string hash = Sha256Hex(std::string_view("solid part"));
  const auto model =
      store_->AddCadModel({CadModelId(), hash, "part.stl", LengthUnit::kMetre, "part v2"});
  const auto model_back = store_->CadModel(model);
  ASSERT_TRUE(model_back);
  EXPECT_EQ(model_back->content_hash, hash);
  EXPECT_EQ(model_back->file_name, "part.stl");
  EXPECT_EQ(model_back->units, LengthUnit::kMetre);
  EXPECT_EQ(model_back->name, "part v2");
  EXPECT_EQ(store_->CadModelByHash(hash)->id, model);

  const auto marker = store_->AddMarker({MarkerId(), "qrcm", 17, 35.5});
  const auto marker_back = store_->Marker(marker);
  ASSERT_TRUE(marker_back);
  EXPECT_EQ(marker_back->type, "qrcm");
  EXPECT_EQ(marker_back->code, 17);
  EXPECT_EQ(marker_back->size_mm, 35.5);
  EXPECT_EQ(store_->MarkerByCode("qrcm", 17)->id, marker);
  EXPECT_FALSE(store_->MarkerByCode("qrcm", 18));

  const auto robot = store_->AddRobot({RobotId(), "UR10-2019-123", "UR10"});
  EXPECT_EQ(store_->Robot(robot)->serial, "UR10-2019-123");
  EXPECT_EQ(store_->Robot(robot)->model, "UR10");
  EXPECT_EQ(store_->RobotBySerial("UR10-2019-123")->id, robot);
  const auto rig = store_->AddCameraRig({CameraRigId(), "RIG-7", "L-1", "R-2"});
  const auto rig_back = store_->CameraRig(rig);
  EXPECT_EQ(rig_back->serial, "RIG-7");
  EXPECT_EQ(rig_back->left_camera_serial, "L-1");
  EXPECT_EQ(rig_back->right_camera_serial, "R-2");
  EXPECT_EQ(store_->CameraRigBySerial("RIG-7")->id, rig);

  EXPECT_FALSE(store_->Workstation(WorkstationId(999)));
  EXPECT_FALSE(store_->Marker(MarkerId(999)));
}

TEST_F(StoreTest, DuplicatesAreRefusedWithTheRule) {
  store_->AddWorkstation({WorkstationId(), "A", "", TimePoint{}});
  const auto message = InvalidArgumentMessage([&] {
    store_->AddWorkstation({WorkstationId(), "A", "", TimePoint{}});
  });
  EXPECT_NE(message.find("workstations.name"), std::string::npos) << message;
  store_->AddMarker({MarkerId(), "fpm", 1, 30});
  EXPECT_THROW(store_->AddMarker({MarkerId(), "fpm", 1, 30}), std::invalid_argument);
  EXPECT_EQ(store_->Markers().size(), 1u);
}

TEST_F(StoreTest, MapRoundTripsWithEveryObservation) {
  const auto setup = testing::AddSampleSetup(*store_, 4, "station");
  const ImageHash image = store_->PutImage(testing::RandomBytes(rng_, 500));
  MapRecord map = testing::MakeSampleMap(setup, rng_, 10, 350, {image});
  const MapId id = store_->SaveMap(map);
  const auto back = store_->Map(id);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->id, id);
  testing::ExpectSameMap(map, *back);
  EXPECT_EQ(back->observations[3].accepted, false);
  EXPECT_EQ(back->observations[3].rejection_reason, "disagrees with the map by 3.2 mm");
  EXPECT_EQ(back->observations[4].marker, MarkerId());  // the object itself
  EXPECT_EQ(back->observations[4].camera_from_target.source(), Frame::Object());
  EXPECT_EQ(back->markers[0].marker_from_object.target(), Frame::Marker(100));

  const auto summaries = store_->MapsOf(setup.workstation);
  ASSERT_EQ(summaries.size(), 1u);
  EXPECT_EQ(summaries[0].id, id);
  EXPECT_EQ(summaries[0].marker_count, 4);
  EXPECT_EQ(summaries[0].observation_count, 350);
  EXPECT_EQ(summaries[0].quality.rms_rotation_deg, map.quality.rms_rotation_deg);
}

TEST_F(StoreTest, MapSchema2FieldsRoundTripBitForBit) {
  const auto setup = testing::AddSampleSetup(*store_, 4, "station");
  const ImageHash left = store_->PutImage(testing::RandomBytes(rng_, 300));
  const ImageHash right = store_->PutImage(testing::RandomBytes(rng_, 300));
  MapRecord map = testing::MakeSampleMap(setup, rng_, 10, 250, {left, right});
  testing::AddSchema2Fields(map, rng_, {left, right});
  const MapId id = store_->SaveMap(map);
  const auto back = store_->Map(id);
  ASSERT_TRUE(back);
  testing::ExpectSameMap(map, *back);  // covariances, methods, rules, notes, grabs, images
  EXPECT_EQ(back->method, RelationMethod::kJoint);
  ASSERT_EQ(back->markers.size(), 8u);  // a joint and a view-mean relation per marker
  EXPECT_EQ(back->markers[0].method, RelationMethod::kJoint);  // the map's method first
  EXPECT_EQ(back->markers[4].method, RelationMethod::kViewMean);
  ASSERT_TRUE(back->markers[0].covariance);
  EXPECT_GT((*back->markers[0].covariance)[0], 0.0);
  const auto summaries = store_->MapsOf(setup.workstation);
  ASSERT_EQ(summaries.size(), 1u);
  EXPECT_EQ(summaries[0].marker_count, 4);  // markers, not relations
  EXPECT_EQ(summaries[0].method, RelationMethod::kJoint);
  // The right images are references: the garbage collector keeps them, the check verifies them.
  EXPECT_EQ(store_->CollectImageGarbage(std::chrono::seconds(0)).rows_removed, 0);
  EXPECT_TRUE(store_->Check().ok);
}

TEST_F(StoreTest, MarkerToMarkerFramesRoundTrip) {
  auto setup = testing::AddSampleSetup(*store_, 3, "m2m station");
  MapRecord map = testing::MakeSampleMap(setup, rng_, 4, 12);
  map.kind = MapKind::kMarkerToMarker;
  map.object_model = CadModelId();
  map.virtual_frame_markers = {setup.markers[2], setup.markers[0]};  // order is the frame's
  const auto back = store_->Map(store_->SaveMap(map));
  ASSERT_TRUE(back);
  EXPECT_EQ(back->virtual_frame_markers, map.virtual_frame_markers);
  EXPECT_FALSE(back->reference_marker.IsValid());
  map.virtual_frame_markers.clear();
  map.reference_marker = setup.markers[1];
  const auto with_reference = store_->Map(store_->SaveMap(map));
  EXPECT_EQ(with_reference->reference_marker, setup.markers[1]);
  EXPECT_TRUE(with_reference->virtual_frame_markers.empty());
  // Both at once, or a frame on an M2O map, is refused naming the field.
  map.virtual_frame_markers = {setup.markers[0]};
  EXPECT_NE(InvalidArgumentMessage([&] { store_->SaveMap(map); })
                .find("map.virtual_frame_markers: an M2M map has a reference marker or a virtual "
                      "frame, not both"),
            std::string::npos);
  map.virtual_frame_markers.clear();
  map.reference_marker = MarkerId(4242);
  EXPECT_NE(InvalidArgumentMessage([&] {
              store_->SaveMap(map);
            }).find("map.reference_marker = 4242: no such marker"),
            std::string::npos);
}

TEST_F(StoreTest, BadSchema2FieldsAreRefusedNamingTheField) {
  const auto setup = testing::AddSampleSetup(*store_, 2, "station");
  MapRecord map = testing::MakeSampleMap(setup, rng_, 2, 6);
  testing::AddSchema2Fields(map, rng_);
  (*map.markers[0].covariance)[1] += 1.0;  // no longer symmetric
  map.markers.push_back(map.markers[1]);   // the same marker twice with the same method
  map.observations[2].grab_index = -1;
  map.observations[3].rejection_rule = "Not A Rule";
  map.observations[1].right_image = "abc";
  const std::string message = InvalidArgumentMessage([&] { store_->SaveMap(map); });
  for (const char* expected :
       {"map.markers[0].covariance is not symmetric", "map.markers[4].marker",
        "repeats markers[1] with the same method (joint)", "map.observations[2].grab_index",
        "map.observations[3].rejection_rule = 'Not A Rule'", "map.observations[1].right_image"}) {
    EXPECT_NE(message.find(expected), std::string::npos) << expected << " not in: " << message;
  }
  EXPECT_EQ(store_->Info().maps, 0);
}

TEST_F(StoreTest, MarkerToMarkerMapRoundTrips) {
  auto setup = testing::AddSampleSetup(*store_, 3, "m2m station");
  MapRecord map = testing::MakeSampleMap(setup, rng_, 4, 12);
  map.kind = MapKind::kMarkerToMarker;
  map.object_model = CadModelId();
  for (auto& marker : map.markers) {
    marker.marker_from_object = marker.marker_from_object.WithFrames(
        marker.marker_from_object.target(), Frame::Marker(100));
  }
  const auto back = store_->Map(store_->SaveMap(map));
  ASSERT_TRUE(back);
  EXPECT_EQ(back->kind, MapKind::kMarkerToMarker);
  EXPECT_FALSE(back->object_model.IsValid());
  EXPECT_EQ(back->markers.size(), 3u);
}

TEST_F(StoreTest, MapsListNewestFirstAndStatusChanges) {
  const auto setup = testing::AddSampleSetup(*store_, 2, "station");
  std::vector<MapId> ids;
  for (int i = 0; i < 3; ++i) {
    MapRecord map = testing::MakeSampleMap(setup, rng_, 2, 4);
    map.created = TimePoint(std::chrono::seconds(1'700'000'000 + 60 * i));
    ids.push_back(store_->SaveMap(map));
  }
  store_->SetMapStatus(ids[1], MapStatus::kArchived);
  const auto maps = store_->MapsOf(setup.workstation);
  ASSERT_EQ(maps.size(), 3u);
  EXPECT_EQ(maps[0].id, ids[2]);
  EXPECT_EQ(maps[1].id, ids[1]);
  EXPECT_EQ(maps[1].status, MapStatus::kArchived);
  EXPECT_EQ(maps[2].id, ids[0]);
  EXPECT_THROW(store_->SetMapStatus(MapId(12345), MapStatus::kArchived), std::invalid_argument);
}

TEST_F(StoreTest, BadMapIsRefusedAndNothingIsWritten) {
  const auto setup = testing::AddSampleSetup(*store_, 2, "station");
  MapRecord map = testing::MakeSampleMap(setup, rng_, 2, 6);
  map.observations[4].marker = MarkerId(9999);
  auto message = InvalidArgumentMessage([&] { store_->SaveMap(map); });
  EXPECT_NE(message.find("map.observations[4].marker = 9999: no such marker"), std::string::npos)
      << message;
  map.observations[4].marker = setup.markers[1];
  map.observations[2].image = Sha256Hex(std::string_view("never stored"));
  message = InvalidArgumentMessage([&] { store_->SaveMap(map); });
  EXPECT_NE(message.find("map.observations[2].image"), std::string::npos) << message;
  map.observations[2].image.clear();
  map.workstation = WorkstationId(777);
  message = InvalidArgumentMessage([&] { store_->SaveMap(map); });
  EXPECT_NE(message.find("map.workstation = 777"), std::string::npos) << message;
  EXPECT_EQ(store_->Info().maps, 0);
  EXPECT_EQ(store_->Info().observations, 0);
}

TEST_F(StoreTest, StereoHistoryIsNewestFirstAndActivationIsExclusive) {
  const auto rig = store_->AddCameraRig({CameraRigId(), "RIG-1", "L", "R"});
  const auto other_rig = store_->AddCameraRig({CameraRigId(), "RIG-2", "L2", "R2"});
  const ImageHash left = store_->PutImage(testing::RandomBytes(rng_, 300));
  const ImageHash right = store_->PutImage(testing::RandomBytes(rng_, 300));
  std::vector<StereoCalibrationRecord> records;
  std::vector<StereoCalibrationId> ids;
  for (int i = 0; i < 3; ++i) {
    records.push_back(testing::MakeStereoCalibration(
        rig, rng_, 5, TimePoint(std::chrono::seconds(1'700'000'000 + 3600 * i))));
    records.back().views[0].left_image = left;
    records.back().views[0].right_image = right;
    ids.push_back(store_->SaveStereoCalibration(records.back(), /*activate=*/true));
  }
  const auto other = store_->SaveStereoCalibration(
      testing::MakeStereoCalibration(other_rig, rng_, 2, NowUtc()), true);

  const auto history = store_->StereoCalibrationHistory(rig);
  ASSERT_EQ(history.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    testing::ExpectSameStereo(records[2 - i], history[i]);
    EXPECT_EQ(history[i].id, ids[2 - i]);
    EXPECT_EQ(history[i].active, i == 0);
  }
  ASSERT_TRUE(store_->ActiveStereoCalibration(rig));
  EXPECT_EQ(store_->ActiveStereoCalibration(rig)->id, ids[2]);

  store_->ActivateStereoCalibration(ids[0]);
  EXPECT_EQ(store_->ActiveStereoCalibration(rig)->id, ids[0]);
  EXPECT_FALSE(store_->StereoCalibration(ids[2])->active);
  EXPECT_EQ(testing::QueryRawInteger(dir_ / "waymark.db",
                                     "SELECT count(*) FROM stereo_calibrations WHERE is_active = 1 "
                                     "AND rig_id = " +
                                         std::to_string(rig.value())),
            1);
  EXPECT_EQ(store_->ActiveStereoCalibration(other_rig)->id, other);  // other rig untouched

  // Saving without activation keeps the active one.
  store_->SaveStereoCalibration(testing::MakeStereoCalibration(rig, rng_, 2, NowUtc()), false);
  EXPECT_EQ(store_->ActiveStereoCalibration(rig)->id, ids[0]);
  EXPECT_EQ(store_->StereoCalibrationHistory(rig).size(), 4u);
  EXPECT_THROW(store_->ActivateStereoCalibration(StereoCalibrationId(999)), std::invalid_argument);
  EXPECT_EQ(store_->ActiveStereoCalibration(rig)->id, ids[0]);
}

TEST_F(StoreTest, ActivationIsAtomicWhenTheGroupFails) {
  const auto rig = store_->AddCameraRig({CameraRigId(), "RIG-1", "L", "R"});
  const auto first =
      store_->SaveStereoCalibration(testing::MakeStereoCalibration(rig, rng_, 2, NowUtc()), true);
  EXPECT_THROW(store_->Atomically([&] {
    store_->SaveStereoCalibration(testing::MakeStereoCalibration(rig, rng_, 2, NowUtc()), true);
    throw std::runtime_error("solver result rejected by the technician");
  }),
               std::runtime_error);
  EXPECT_EQ(store_->ActiveStereoCalibration(rig)->id, first);
  EXPECT_EQ(store_->StereoCalibrationHistory(rig).size(), 1u);
}

TEST_F(StoreTest, HandEyeHistoryPerRobotAndRig) {
  const auto robot = store_->AddRobot({RobotId(), "UR-1", "UR10"});
  const auto robot2 = store_->AddRobot({RobotId(), "UR-2", "UR10"});
  const auto rig = store_->AddCameraRig({CameraRigId(), "RIG-1", "L", "R"});
  const ImageHash image = store_->PutImage(testing::RandomBytes(rng_, 64));
  std::vector<HandEyeCalibrationRecord> records;
  std::vector<HandEyeCalibrationId> ids;
  for (int i = 0; i < 3; ++i) {
    records.push_back(testing::MakeHandEyeCalibration(
        robot, rig, rng_, 4, TimePoint(std::chrono::seconds(1'700'000'000 + 100 * i))));
    records.back().views[1].image = image;
    // Schema v2: the identified kinematics X belongs to (any text; the store keeps it verbatim).
    if (i == 1) records.back().kinematics_json = R"({"a": [0, -0.612, -0.5723, 0, 0, 0]})";
    ids.push_back(store_->SaveHandEyeCalibration(records.back(), i != 1));
  }
  const auto other = store_->SaveHandEyeCalibration(
      testing::MakeHandEyeCalibration(robot2, rig, rng_, 3, NowUtc()), true);
  const auto history = store_->HandEyeHistory(robot, rig);
  ASSERT_EQ(history.size(), 3u);
  for (int i = 0; i < 3; ++i) testing::ExpectSameHandEye(records[2 - i], history[i]);
  EXPECT_EQ(store_->ActiveHandEye(robot, rig)->id, ids[2]);
  store_->ActivateHandEyeCalibration(ids[1]);
  EXPECT_EQ(store_->ActiveHandEye(robot, rig)->id, ids[1]);
  EXPECT_FALSE(store_->HandEyeCalibration(ids[2])->active);
  EXPECT_EQ(store_->ActiveHandEye(robot2, rig)->id, other);
  EXPECT_FALSE(store_->ActiveHandEye(robot2, CameraRigId(99)));
  EXPECT_THROW(store_->SaveHandEyeCalibration(
                   testing::MakeHandEyeCalibration(RobotId(99), rig, rng_, 1, NowUtc()), true),
               std::invalid_argument);
}

TEST_F(StoreTest, JobsAndStepsRoundTrip) {
  const auto setup = testing::AddSampleSetup(*store_, 2, "station");
  const MapId map = store_->SaveMap(testing::MakeSampleMap(setup, rng_, 2, 4));
  const auto robot = store_->AddRobot({RobotId(), "UR-1", "UR10"});
  JobRecord job;
  job.workstation = setup.workstation;
  job.map = map;
  job.robot = robot;
  job.kind = "pick";
  job.started = TimePoint(std::chrono::seconds(1'700'000'000));
  const JobId id = store_->StartJob(job);
  std::vector<JobStepRecord> steps;
  for (int i = 0; i < 4; ++i) {
    JobStepRecord step;
    step.step_index = i;
    step.support_point = i / 2;
    step.object_from_support = testing::RandomPose(rng_, Frame::Object());
    step.base_from_object_detected = testing::RandomPose(rng_, Frame::Base(), Frame::Object());
    step.base_from_flange_commanded = testing::RandomPose(rng_, Frame::Base(), Frame::Flange());
    step.detection_ms = 120.5 + i;
    step.motion_ms = 900.25 + i;
    step.time = job.started + std::chrono::seconds(i);
    store_->AppendJobStep(id, step);
    steps.push_back(step);
  }
  EXPECT_THROW(store_->AppendJobStep(id, steps[1]), std::invalid_argument);  // same step_index
  EXPECT_THROW(store_->AppendJobStep(JobId(999), steps[0]), std::invalid_argument);
  store_->FinishJob(id, JobStatus::kSucceeded, "placed within 0.4 mm");
  EXPECT_THROW(store_->FinishJob(id, JobStatus::kRunning, ""), std::invalid_argument);

  const auto back = store_->Job(id);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->workstation, setup.workstation);
  EXPECT_EQ(back->map, map);
  EXPECT_EQ(back->robot, robot);
  EXPECT_EQ(back->kind, "pick");
  EXPECT_EQ(back->started, job.started);
  ASSERT_TRUE(back->finished);
  EXPECT_EQ(back->status, JobStatus::kSucceeded);
  EXPECT_EQ(back->message, "placed within 0.4 mm");
  const auto steps_back = store_->JobSteps(id);
  ASSERT_EQ(steps_back.size(), steps.size());
  for (std::size_t i = 0; i < steps.size(); ++i) {
    EXPECT_EQ(steps_back[i].step_index, steps[i].step_index);
    EXPECT_EQ(steps_back[i].support_point, steps[i].support_point);
    testing::ExpectSamePose(steps[i].object_from_support, steps_back[i].object_from_support, "ofs");
    testing::ExpectSamePose(steps[i].base_from_object_detected,
                            steps_back[i].base_from_object_detected, "bfo");
    testing::ExpectSamePose(steps[i].base_from_flange_commanded,
                            steps_back[i].base_from_flange_commanded, "bff");
    EXPECT_EQ(steps_back[i].detection_ms, steps[i].detection_ms);
    EXPECT_EQ(steps_back[i].motion_ms, steps[i].motion_ms);
    EXPECT_EQ(steps_back[i].time, steps[i].time);
  }
}

TEST_F(StoreTest, JobsListNewestFirstWithLimitAndFilter) {
  const auto a = testing::AddSampleSetup(*store_, 1, "A");
  const auto b = testing::AddSampleSetup(*store_, 1, "B");
  for (int i = 0; i < 10; ++i) {
    JobRecord job;
    job.workstation = i % 2 ? a.workstation : b.workstation;
    job.kind = "place";
    job.started = TimePoint(std::chrono::seconds(1'700'000'000 + i));
    store_->StartJob(job);
  }
  const auto all = store_->Jobs({});
  ASSERT_EQ(all.size(), 10u);
  for (std::size_t i = 1; i < all.size(); ++i) EXPECT_GT(all[i - 1].started, all[i].started);
  const auto at_a = store_->Jobs({a.workstation, 3});
  ASSERT_EQ(at_a.size(), 3u);
  for (const auto& job : at_a) EXPECT_EQ(job.workstation, a.workstation);
  EXPECT_EQ(at_a[0].started, TimePoint(std::chrono::seconds(1'700'000'009)));
  EXPECT_THROW(store_->Jobs({std::nullopt, -1}), std::invalid_argument);
}

TEST_F(StoreTest, DeletingAWorkstationCascadesToArchivedMapsOnly) {
  const auto setup = testing::AddSampleSetup(*store_, 2, "station");
  const ImageHash image = store_->PutImage(testing::RandomBytes(rng_, 100));
  const MapId map = store_->SaveMap(testing::MakeSampleMap(setup, rng_, 2, 8, {image}));
  auto message = InvalidArgumentMessage([&] { store_->DeleteWorkstation(setup.workstation); });
  EXPECT_NE(message.find("1 active map(s)"), std::string::npos) << message;
  store_->SetMapStatus(map, MapStatus::kArchived);
  store_->DeleteWorkstation(setup.workstation);
  EXPECT_FALSE(store_->Workstation(setup.workstation));
  EXPECT_FALSE(store_->Map(map));
  const auto info = store_->Info();
  EXPECT_EQ(info.maps, 0);
  EXPECT_EQ(info.observations, 0);
  EXPECT_EQ(testing::QueryRawInteger(dir_ / "waymark.db", "SELECT count(*) FROM map_markers"), 0);
  // Markers, the CAD model and the image are shared things and stay.
  EXPECT_EQ(store_->Markers().size(), 2u);
  EXPECT_TRUE(store_->CadModel(setup.model));
  EXPECT_EQ(info.images, 1);
  EXPECT_THROW(store_->DeleteWorkstation(setup.workstation), std::invalid_argument);
}

TEST_F(StoreTest, WorkstationWithJobLogsCannotBeDeleted) {
  const auto setup = testing::AddSampleSetup(*store_, 1, "station");
  const MapId map = store_->SaveMap(testing::MakeSampleMap(setup, rng_, 1, 2));
  JobRecord job;
  job.workstation = setup.workstation;
  job.map = map;
  job.kind = "pick";
  store_->StartJob(job);
  store_->SetMapStatus(map, MapStatus::kArchived);
  const auto message =
      InvalidArgumentMessage([&] { store_->DeleteWorkstation(setup.workstation); });
  EXPECT_NE(message.find("job log"), std::string::npos) << message;
  const auto map_message = InvalidArgumentMessage([&] { store_->DeleteMap(map); });
  EXPECT_NE(map_message.find("used by 1 job log"), std::string::npos) << map_message;
  EXPECT_TRUE(store_->Map(map));
}

TEST_F(StoreTest, DeleteMapRemovesItsRowsOnly) {
  const auto setup = testing::AddSampleSetup(*store_, 2, "station");
  const MapId keep = store_->SaveMap(testing::MakeSampleMap(setup, rng_, 2, 6));
  const MapId drop = store_->SaveMap(testing::MakeSampleMap(setup, rng_, 2, 9));
  store_->DeleteMap(drop);
  EXPECT_FALSE(store_->Map(drop));
  EXPECT_EQ(store_->Map(keep)->observations.size(), 6u);
  EXPECT_EQ(store_->Info().observations, 6);
  EXPECT_THROW(store_->DeleteMap(drop), std::invalid_argument);
}

TEST_F(StoreTest, ImagesAreContentAddressedAndVerified) {
  const auto bytes = testing::RandomBytes(rng_, 4096);
  const ImageHash hash = store_->PutImage(bytes);
  EXPECT_EQ(hash, Sha256Hex(bytes));
  EXPECT_EQ(store_->PutImage(bytes), hash);  // same bytes, same file
  EXPECT_EQ(store_->Info().images, 1);
  EXPECT_EQ(store_->Info().image_bytes, 4096);
  const auto file = dir_ / "waymark.db.images" / hash;
  EXPECT_EQ(testing::ReadFileBytes(file), bytes);
  EXPECT_EQ(store_->ReadImage(hash), bytes);
  EXPECT_THROW(store_->ReadImage(Sha256Hex(std::string_view("unknown"))), std::invalid_argument);

  // A damaged file is detected by its hash, by ReadImage and by Check.
  const auto setup = testing::AddSampleSetup(*store_, 1, "station");
  store_->SaveMap(testing::MakeSampleMap(setup, rng_, 1, 2, {hash}));
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out << "not the image";
  }
  EXPECT_THROW(store_->ReadImage(hash), EnvironmentError);
  const CheckReport report = store_->Check();
  EXPECT_FALSE(report.ok);
  ASSERT_EQ(report.problems.size(), 1u);
  EXPECT_NE(report.problems[0].find(hash), std::string::npos);
}

TEST_F(StoreTest, GarbageCollectionRemovesOnlyUnreferencedImages) {
  const auto setup = testing::AddSampleSetup(*store_, 1, "station");
  const ImageHash used = store_->PutImage(testing::RandomBytes(rng_, 100));
  const ImageHash calibration_image = store_->PutImage(testing::RandomBytes(rng_, 100));
  const ImageHash unused = store_->PutImage(testing::RandomBytes(rng_, 100));
  store_->SaveMap(testing::MakeSampleMap(setup, rng_, 1, 2, {used}));
  const auto rig = store_->AddCameraRig({CameraRigId(), "RIG", "L", "R"});
  auto stereo = testing::MakeStereoCalibration(rig, rng_, 1, NowUtc());
  stereo.views[0].right_image = calibration_image;
  store_->SaveStereoCalibration(stereo, true);
  // Leftovers of a writer killed between writing and recording, and a stranger's file.
  const auto images = dir_ / "waymark.db.images";
  std::ofstream(images / ".tmp-deadbeef-1-0") << "partial";
  const std::string orphan = Sha256Hex(std::string_view("orphan"));
  std::ofstream(images / orphan) << "orphan";
  std::ofstream(images / "README") << "not ours";

  // Young images are protected by min_age (a capture session may still be referring to them).
  ImageGcReport report = store_->CollectImageGarbage(std::chrono::hours(1));
  EXPECT_EQ(report.rows_removed, 0);
  EXPECT_EQ(report.files_removed, 2);  // the temporary and the unrecorded file
  report = store_->CollectImageGarbage(std::chrono::seconds(0));
  EXPECT_EQ(report.rows_removed, 1);
  EXPECT_EQ(report.files_removed, 1);
  EXPECT_EQ(report.bytes_removed, 100);
  EXPECT_FALSE(std::filesystem::exists(images / unused));
  EXPECT_TRUE(std::filesystem::exists(images / used));
  EXPECT_TRUE(std::filesystem::exists(images / calibration_image));
  EXPECT_TRUE(std::filesystem::exists(images / "README"));
  EXPECT_TRUE(store_->Check().ok);
  EXPECT_EQ(store_->Info().images, 2);
}

TEST_F(StoreTest, AtomicallyGroupsChangesAndRollsThemBackTogether) {
  const auto setup = testing::AddSampleSetup(*store_, 1, "station");
  EXPECT_THROW(store_->Atomically([&] {
    store_->AddWorkstation({WorkstationId(), "second", "", TimePoint{}});
    store_->SaveMap(testing::MakeSampleMap(setup, rng_, 1, 3));
    MapRecord bad = testing::MakeSampleMap(setup, rng_, 1, 3);
    bad.name.clear();
    store_->SaveMap(bad);
  }),
               std::invalid_argument);
  EXPECT_EQ(store_->Workstations().size(), 1u);
  EXPECT_EQ(store_->Info().maps, 0);
  store_->Atomically([&] {
    store_->AddWorkstation({WorkstationId(), "second", "", TimePoint{}});
    store_->SaveMap(testing::MakeSampleMap(setup, rng_, 1, 3));
  });
  EXPECT_EQ(store_->Workstations().size(), 2u);
  EXPECT_EQ(store_->Info().maps, 1);
}

TEST_F(StoreTest, BackupIsACompleteIndependentCopy) {
  const auto setup = testing::AddSampleSetup(*store_, 2, "station");
  const ImageHash image = store_->PutImage(testing::RandomBytes(rng_, 256));
  const MapRecord map = testing::MakeSampleMap(setup, rng_, 3, 20, {image});
  const MapId id = store_->SaveMap(map);
  const auto destination = dir_ / "backup.db";
  store_->Backup(destination);
  EXPECT_THROW(store_->Backup(destination), std::invalid_argument);  // never overwrites
  EXPECT_THROW(store_->Backup(dir_ / "missing" / "b.db"), EnvironmentError);
  store_->DeleteMap(id);  // the copy must not change
  SqliteStoreOptions existing;
  existing.create_if_missing = false;
  auto copy = OpenSqliteStore(destination, existing);
  const auto back = copy->Map(id);
  ASSERT_TRUE(back);
  testing::ExpectSameMap(map, *back);
  EXPECT_TRUE(copy->Check().ok);
  EXPECT_EQ(copy->ReadImage(image).size(), 256u);
  EXPECT_EQ(copy->Info().schema_version, kSchemaVersion);
}

TEST(StoreLocation, FollowsXdgDataHome) {
  const char* old_xdg = std::getenv("XDG_DATA_HOME");
  const std::string saved = old_xdg ? old_xdg : "";
  setenv("XDG_DATA_HOME", "/data/xdg", 1);
  EXPECT_EQ(DefaultDatabasePath(), std::filesystem::path("/data/xdg/waymark/waymark.db"));
  setenv("XDG_DATA_HOME", "relative/ignored", 1);  // the spec says: ignore relative paths
  setenv("HOME", std::getenv("HOME") ? std::getenv("HOME") : "/root", 1);
  EXPECT_EQ(DefaultDatabasePath(),
            std::filesystem::path(std::getenv("HOME")) / ".local/share/waymark/waymark.db");
  if (old_xdg) {
    setenv("XDG_DATA_HOME", saved.c_str(), 1);
  } else {
    unsetenv("XDG_DATA_HOME");
  }
  EXPECT_EQ(DefaultImageDirectory("/a/b/w.db"), std::filesystem::path("/a/b/w.db.images"));
}

TEST(StoreOptions, ValidateNamesEveryBadField) {
  SqliteStoreOptions options;
  EXPECT_TRUE(options.Validate().empty());
  options.busy_timeout_ms = -5;
  options.max_page_count = -1;
  const auto problems = options.Validate();
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_NE(problems[0].find("busy_timeout_ms = -5"), std::string::npos);
  EXPECT_NE(problems[1].find("max_page_count = -1"), std::string::npos);
  TempDir dir;
  EXPECT_THROW(OpenSqliteStore(dir / "x.db", options), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(dir / "x.db"));
}

}  // namespace
}  // namespace waymark::store

// SPDX-License-Identifier: GPL-3.0-or-later
// A built map into the store and back (workflows/map_store.h): LoadMarkerMap gives back the map
// that was built (poses and covariances bit for bit), every observation per view and grab is kept
// with its decision, a rebuild archives the previous map and keeps it, a failed save changes
// nothing. The results are made with mapping::BuildMap on synthetic observations
// (mapping_test_util.h), as MapBuildSession::Solve makes them.
#include "engine/workflows/map_store.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "engine/core/errors.h"
#include "engine/mapping/mapping_test_util.h"
#include "engine/store/content_hash.h"
#include "engine/store/sqlite_store.h"

namespace waymark::workflows {
namespace {

using mapping::testing::Fpm;
using mapping::testing::ObjectNoise;
using mapping::testing::SyntheticScene;

class TempStore {
 public:
  TempStore()
      : dir_(std::filesystem::temp_directory_path() /
             ("waymark_map_store_" + std::to_string(::getpid()) + "_" +
              std::to_string(counter_++))) {
    std::filesystem::create_directories(dir_);
    store_ = store::OpenSqliteStore(dir_ / "w.db");
  }
  ~TempStore() {
    store_.reset();
    std::filesystem::remove_all(dir_);
  }
  store::Store& operator*() { return *store_; }
  store::Store* operator->() { return store_.get(); }
  const std::filesystem::path& dir() const { return dir_; }

 private:
  static inline int counter_ = 0;
  std::filesystem::path dir_;
  std::unique_ptr<store::Store> store_;
};

const std::string kModelHash = store::Sha256Hex(std::string_view("demo part cad"));

// An M2O result: 6 views of 4 grabs; view 2's object detection is 1.5 mm off (the proposal
// rejects it), the technician rejects view 4 and accepts nothing else against the proposal;
// grab 1 of view 0 carries a detection flag (left out of that view's mean).
MapBuildSessionResult M2oResult(std::uint64_t seed = 3) {
  SyntheticScene scene({5, 6, 7, 8}, seed);
  mapping::MapBuildInput input = scene.M2oInput(6, 4, ObjectNoise{});
  const Pose view2 = SyntheticScene::ViewPose(2, 6);
  Vector6d offset = Vector6d::Zero();
  offset[3] = 0.0015;
  input.views[2] = scene.View(view2, 4, ObjectNoise{}, true, offset);
  detection::DetectionFlag flag;
  flag.rule = "low_edge_support";
  flag.value = 41.0;
  flag.limit = 60.0;
  flag.unit = "%";
  flag.message = "41 % of the model's edges have image support (at least 60 % expected)";
  input.views[0].grabs[1].object->flags.push_back(flag);
  std::vector<mapping::ViewVerdict> verdicts(6);
  verdicts[4].decision = mapping::ViewDecision::kReject;
  verdicts[4].note = "a cable lies across marker 7";
  MapBuildSessionResult result;
  result.status = MapBuildSessionStatus::kOk;
  result.target.kind = mapping::MapKind::kMarkerToObject;
  result.build = mapping::BuildMap(input, verdicts);
  result.input = std::move(input);
  result.evidence.resize(result.build.views.size());
  return result;
}

MapBuildSessionResult M2mResult() {
  SyntheticScene scene({10, 11, 12, 13}, 9);
  mapping::MapBuildInput input;
  input.kind = mapping::MapKind::kMarkerToMarker;
  input.virtual_frame_markers = {Fpm(10), Fpm(11), Fpm(12)};
  input.rig = scene.rig();
  input.layouts = scene.Layouts();
  for (int j = 0; j < 5; ++j) {
    input.views.push_back(scene.View(SyntheticScene::ViewPose(j, 5), 3, ObjectNoise{}, false));
  }
  MapBuildSessionResult result;
  result.status = MapBuildSessionStatus::kOk;
  result.target.kind = mapping::MapKind::kMarkerToMarker;
  result.target.virtual_frame_markers = input.virtual_frame_markers;
  result.build = mapping::BuildMap(input);
  result.input = std::move(input);
  result.evidence.resize(result.build.views.size());
  return result;
}

MapSaveOptions M2oOptions(const std::string& workstation = "station A") {
  MapSaveOptions options;
  options.workstation = workstation;
  options.object_model_hash = kModelHash;
  options.object_model_file = "/some/where/demo_part_cad.obj";
  return options;
}

void ExpectSameMarkerMap(const mapping::MarkerMap& expected, const mapping::MarkerMap& actual) {
  EXPECT_EQ(expected.kind, actual.kind);
  EXPECT_EQ(expected.method, actual.method);
  EXPECT_EQ(expected.reference_marker, actual.reference_marker);
  EXPECT_EQ(expected.virtual_frame_markers, actual.virtual_frame_markers);
  ASSERT_EQ(expected.relations.size(), actual.relations.size());
  for (std::size_t i = 0; i < expected.relations.size(); ++i) {
    const mapping::MarkerRelation& e = expected.relations[i];
    const mapping::MarkerRelation& a = actual.relations[i];
    EXPECT_EQ(e.marker, a.marker);
    // Poses and covariances are kept bit for bit.
    EXPECT_EQ(e.marker_from_object.matrix(), a.marker_from_object.matrix()) << e.marker.ToString();
    EXPECT_EQ(e.marker_from_object.target(), a.marker_from_object.target());
    EXPECT_EQ(e.marker_from_object.source(), a.marker_from_object.source());
    EXPECT_EQ(e.covariance, a.covariance) << e.marker.ToString();
    EXPECT_EQ(e.views, a.views);
    // Spreads are stored in mm and degrees: back in metres and radians to the last bits.
    EXPECT_NEAR(e.spread_translation_m, a.spread_translation_m, 1e-15);
    EXPECT_NEAR(e.spread_rotation_rad, a.spread_rotation_rad, 1e-15);
    EXPECT_NEAR(e.max_translation_m, a.max_translation_m, 1e-15);
    EXPECT_NEAR(e.max_rotation_rad, a.max_rotation_rad, 1e-15);
  }
}

TEST(MapStore, TheBuiltResultIsAsExpected) {
  // The premises of the tests below: a joint map, view 2 rejected by the proposal, view 4 by
  // the technician, a covariance on every relation.
  const MapBuildSessionResult result = M2oResult();
  ASSERT_TRUE(result.build.IsUsable()) << result.build.message;
  EXPECT_EQ(result.build.map.method, mapping::RelationMethod::kJoint);
  ASSERT_EQ(result.build.map.relations.size(), 4u);
  ASSERT_EQ(result.build.view_mean.size(), 4u);
  EXPECT_FALSE(result.build.views[2].accepted);
  EXPECT_FALSE(result.build.views[2].proposal.accept);
  EXPECT_TRUE(result.build.views[4].proposal.accept);
  EXPECT_FALSE(result.build.views[4].accepted);
  EXPECT_FALSE(result.build.views[0].summary.object_from_flagged_grabs);
  for (const auto& r : result.build.map.relations) EXPECT_GT(r.covariance(5, 5), 0.0);
}

TEST(MapStore, LoadGivesBackTheMapThatWasSaved) {
  TempStore store;
  const MapBuildSessionResult result = M2oResult();
  const SavedMap saved = SaveMapBuild(*store, result, M2oOptions());
  EXPECT_TRUE(saved.workstation_created);
  EXPECT_TRUE(saved.archived.empty());
  ExpectSameMarkerMap(result.build.map, LoadMarkerMap(*store, saved.id));
  EXPECT_EQ(ActiveMapOf(*store, "station A", mapping::MapKind::kMarkerToObject), saved.id);
  EXPECT_FALSE(ActiveMapOf(*store, "station A", mapping::MapKind::kMarkerToMarker));
  EXPECT_FALSE(ActiveMapOf(*store, "station B", mapping::MapKind::kMarkerToObject));

  const auto record = store->Map(saved.id);
  ASSERT_TRUE(record);
  EXPECT_EQ(record->name, "M2O map of station A");
  EXPECT_EQ(record->quality.view_count, 6);
  EXPECT_EQ(record->quality.accepted_view_count, 4);
  // The view-mean relations are kept beside the joint ones, each with its covariance.
  ASSERT_EQ(record->markers.size(), 8u);
  for (std::size_t i = 0; i < 8; ++i) {
    EXPECT_EQ(record->markers[i].method,
              i < 4 ? store::RelationMethod::kJoint : store::RelationMethod::kViewMean);
    EXPECT_TRUE(record->markers[i].covariance);
  }
  EXPECT_EQ(record->markers[4].marker_from_object.matrix(),
            result.build.view_mean[0].marker_from_object.matrix());
  const auto model = store->CadModelByHash(kModelHash);
  ASSERT_TRUE(model);
  EXPECT_EQ(record->object_model, model->id);
  EXPECT_EQ(model->file_name, "demo_part_cad.obj");
  const auto marker7 = store->MarkerByCode("fpm", 7);
  ASSERT_TRUE(marker7);
  EXPECT_EQ(marker7->size_mm, 60.0);
}

TEST(MapStore, EveryObservationIsKeptWithItsDecision) {
  TempStore store;
  const MapBuildSessionResult result = M2oResult();
  const auto record = store->Map(SaveMapBuild(*store, result, M2oOptions()).id);
  ASSERT_TRUE(record);
  // 6 views x 4 grabs x (the object + 4 markers).
  ASSERT_EQ(record->observations.size(), 6u * 4u * 5u);
  const auto marker5 = store->MarkerByCode("fpm", 5)->id;
  int object_rows = 0;
  for (const store::MapObservationRecord& o : record->observations) {
    const bool object = !o.marker.IsValid();
    object_rows += object ? 1 : 0;
    EXPECT_GE(o.grab_index, 0);
    EXPECT_LT(o.grab_index, 4);
    if (o.view_index == 2) {  // the view whose object was 1.5 mm off: the proposal's rule
      EXPECT_FALSE(o.accepted);
      EXPECT_NE(o.rejection_rule.find("inconsistent_view"), std::string::npos) << o.rejection_rule;
      EXPECT_FALSE(o.rejection_reason.empty());
    } else if (o.view_index == 4) {  // the technician's rejection, with the note
      EXPECT_FALSE(o.accepted);
      EXPECT_EQ(o.rejection_rule, "technician");
      EXPECT_EQ(o.technician_note, "a cable lies across marker 7");
      EXPECT_EQ(o.rejection_reason, "rejected by the technician: a cable lies across marker 7");
    } else if (o.view_index == 0 && o.grab_index == 1 && object) {  // the flagged grab
      EXPECT_FALSE(o.accepted);
      EXPECT_EQ(o.rejection_rule, "low_edge_support");
      EXPECT_NE(o.rejection_reason.find("left out of the view's object mean"), std::string::npos);
    } else {
      EXPECT_TRUE(o.accepted) << "view " << o.view_index << " grab " << o.grab_index;
      EXPECT_TRUE(o.rejection_rule.empty());
    }
  }
  EXPECT_EQ(object_rows, 24);
  // The poses are the grabs' own.
  const auto& grab = result.input.views[3].grabs[2];
  for (const store::MapObservationRecord& o : record->observations) {
    if (o.view_index != 3 || o.grab_index != 2) continue;
    if (!o.marker.IsValid()) {
      EXPECT_EQ(o.camera_from_target.matrix(), grab.object->camera_from_object.matrix());
    } else if (o.marker == marker5) {
      EXPECT_EQ(o.camera_from_target.matrix(), grab.markers.markers[0].camera_from_marker.matrix());
    }
  }
  // The relation's observation count: its marker's grabs in the four accepted views.
  EXPECT_EQ(record->markers[0].observation_count, 4 * 4);
}

TEST(MapStore, TheViewImagesAreStoredWithTheFirstGrab) {
  TempStore store;
  MapBuildSessionResult result = M2oResult();
  // View 0 kept as pixels (PNG-encoded), view 1 as files, the others without images.
  result.evidence[0].images.left = Image8(32, 24, 40);
  result.evidence[0].images.right = Image8(32, 24, 80);
  const auto left_file = store.dir() / "view_001_left.png";
  const auto right_file = store.dir() / "view_001_right.png";
  std::ofstream(left_file) << "left bytes";
  std::ofstream(right_file) << "right bytes";
  result.evidence[1].left_file = left_file;
  result.evidence[1].right_file = right_file;
  const auto record = store->Map(SaveMapBuild(*store, result, M2oOptions()).id);
  ASSERT_TRUE(record);
  for (const store::MapObservationRecord& o : record->observations) {
    const bool with_images = o.view_index <= 1 && o.grab_index == 0;
    EXPECT_EQ(o.image.empty(), !with_images);
    EXPECT_EQ(o.right_image.empty(), !with_images);
    if (o.view_index == 1 && with_images) {
      const auto bytes = store->ReadImage(o.right_image);
      EXPECT_EQ(std::string(bytes.begin(), bytes.end()), "right bytes");
    }
  }
  EXPECT_EQ(store->Info().images, 4);
  EXPECT_TRUE(store->Check().ok);
  // Without images nothing is stored.
  MapSaveOptions options = M2oOptions();
  options.save_images = false;
  SaveMapBuild(*store, result, options);
  EXPECT_EQ(store->Info().images, 4);
}

TEST(MapStore, RebuildingArchivesThePreviousMapAndKeepsIt) {
  TempStore store;
  const SavedMap first = SaveMapBuild(*store, M2oResult(3), M2oOptions());
  const SavedMap m2m = SaveMapBuild(*store, M2mResult(), [] {
    MapSaveOptions o;
    o.workstation = "station A";
    return o;
  }());
  const MapBuildSessionResult rebuilt = M2oResult(4);
  const SavedMap second = SaveMapBuild(*store, rebuilt, M2oOptions());
  EXPECT_FALSE(second.workstation_created);
  EXPECT_EQ(second.workstation, first.workstation);
  ASSERT_EQ(second.archived.size(), 1u);  // the M2O map only: the M2M map stays active
  EXPECT_EQ(second.archived[0], first.id);
  const auto maps = store->MapsOf(first.workstation);
  ASSERT_EQ(maps.size(), 3u);  // history kept
  for (const store::MapSummary& summary : maps) {
    EXPECT_EQ(summary.status,
              summary.id == first.id ? store::MapStatus::kArchived : store::MapStatus::kActive);
  }
  EXPECT_EQ(ActiveMapOf(*store, "station A", mapping::MapKind::kMarkerToObject), second.id);
  EXPECT_EQ(ActiveMapOf(*store, "station A", mapping::MapKind::kMarkerToMarker), m2m.id);
  // The archived map is still readable as it was.
  ExpectSameMarkerMap(M2oResult(3).build.map, LoadMarkerMap(*store, first.id));
  ExpectSameMarkerMap(rebuilt.build.map, LoadMarkerMap(*store, second.id));
  // Without archiving, both stay active (the newest is the workstation's).
  MapSaveOptions keep = M2oOptions();
  keep.archive_previous = false;
  const SavedMap third = SaveMapBuild(*store, rebuilt, keep);
  EXPECT_TRUE(third.archived.empty());
  EXPECT_EQ(store->Map(second.id)->status, store::MapStatus::kActive);
}

TEST(MapStore, MarkerToMarkerVirtualFrameRoundTrips) {
  TempStore store;
  const MapBuildSessionResult result = M2mResult();
  ASSERT_TRUE(result.build.IsUsable()) << result.build.message;
  MapSaveOptions options;
  options.workstation = "station M";
  options.name = "M2M of the fixture";
  const SavedMap saved = SaveMapBuild(*store, result, options);
  ExpectSameMarkerMap(result.build.map, LoadMarkerMap(*store, saved.id));
  const auto record = store->Map(saved.id);
  EXPECT_EQ(record->name, "M2M of the fixture");
  EXPECT_FALSE(record->object_model.IsValid());
  ASSERT_EQ(record->virtual_frame_markers.size(), 3u);
  EXPECT_EQ(store->Marker(record->virtual_frame_markers[1])->code, 11);
  // M2M: markers only, no object rows.
  for (const auto& o : record->observations) EXPECT_TRUE(o.marker.IsValid());
}

TEST(MapStore, AFailedSaveLeavesTheStoreUnchanged) {
  TempStore store;
  // Marker fpm 7 exists with another size: found after the workstation, model and images were
  // written inside the transaction, so all of them roll back.
  store->AddMarker({store::MarkerId(), "fpm", 7, 50.0});
  MapBuildSessionResult result = M2oResult();
  result.evidence[0].images.left = Image8(16, 12, 1);
  result.evidence[0].images.right = Image8(16, 12, 2);
  try {
    SaveMapBuild(*store, result, M2oOptions());
    FAIL() << "a marker of another size was accepted";
  } catch (const BadInput& error) {
    EXPECT_NE(std::string(error.what())
                  .find("marker fpm 7 is stored with 50.000 mm, but the map "
                        "was built with 60.000 mm"),
              std::string::npos)
        << error.what();
  }
  const store::StoreInfo info = store->Info();
  EXPECT_EQ(info.workstations, 0);
  EXPECT_EQ(info.maps, 0);
  EXPECT_EQ(info.observations, 0);
  EXPECT_EQ(info.images, 0);
  EXPECT_FALSE(store->CadModelByHash(kModelHash));
  EXPECT_EQ(store->Markers().size(), 1u);
  // And a store failure in the middle (an image file that cannot be read) likewise.
  MapBuildSessionResult missing = M2oResult();
  missing.evidence[3].left_file = store.dir() / "no_such_image.png";
  store->AddWorkstation({store::WorkstationId(), "station A", "", store::TimePoint{}});
  const SavedMap before = SaveMapBuild(*store, M2oResult(5), [] {
    MapSaveOptions o = M2oOptions();
    o.save_images = false;
    return o;
  }());
  EXPECT_THROW(SaveMapBuild(*store, missing, M2oOptions()), EnvironmentError);
  EXPECT_EQ(store->Info().maps, 1);
  EXPECT_EQ(store->Map(before.id)->status, store::MapStatus::kActive);  // not archived
}

TEST(MapStore, BadInputIsRefusedBeforeAnythingIsWritten) {
  TempStore store;
  auto message = [&](const MapBuildSessionResult& result, const MapSaveOptions& options) {
    try {
      SaveMapBuild(*store, result, options);
    } catch (const BadInput& error) {
      return std::string(error.what());
    }
    return std::string("(saved)");
  };
  const MapBuildSessionResult good = M2oResult();
  MapBuildSessionResult cancelled = good;
  cancelled.status = MapBuildSessionStatus::kCancelled;
  cancelled.message = "cancelled by the technician";
  EXPECT_NE(message(cancelled, M2oOptions()).find("gave no map (cancelled by the technician)"),
            std::string::npos);
  MapSaveOptions options = M2oOptions();
  options.workstation.clear();
  options.object_model_hash = "abc";
  const std::string both = message(good, options);
  EXPECT_NE(both.find("workstation: empty"), std::string::npos) << both;
  EXPECT_NE(both.find("object_model_hash: 'abc'"), std::string::npos) << both;
  options = M2oOptions();
  options.object_model_hash.clear();
  options.object_model_file.clear();
  EXPECT_NE(message(good, options).find("an M2O map needs the SHA-256"), std::string::npos);
  options = M2oOptions();
  options.object_model_file.clear();  // a model not in the store needs its file name
  EXPECT_NE(message(good, options).find("object_model_file: empty"), std::string::npos);
  MapBuildSessionResult no_layout = good;
  no_layout.input.layouts.pop_back();
  EXPECT_NE(message(no_layout, M2oOptions()).find("marker fpm 8 has no layout"), std::string::npos);
  EXPECT_EQ(store->Info().maps, 0);
  EXPECT_EQ(store->Info().workstations, 0);
  try {
    LoadMarkerMap(*store, store::MapId(77));
    FAIL() << "an unknown map was loaded";
  } catch (const BadInput& error) {
    EXPECT_NE(std::string(error.what()).find("no map with id 77"), std::string::npos);
  }
}

}  // namespace
}  // namespace waymark::workflows

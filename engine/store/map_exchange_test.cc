// SPDX-License-Identifier: GPL-3.0-or-later
// Map export/import: a map moves between stores with its markers, model and observations;
// broken documents are refused naming the field; an import is all or nothing.
#include "engine/store/map_exchange.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <random>

#include "engine/store/sqlite_store.h"
#include "engine/store/store_test_util.h"

namespace waymark::store {
namespace {

std::string ImportError(Store& store, const std::string& text) {
  try {
    ImportMapJson(store, text, "map.json");
  } catch (const std::invalid_argument& error) {
    return error.what();
  }
  return "(accepted)";
}

class MapExchangeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    source_ = OpenSqliteStore(dir_ / "a.db");
    target_ = OpenSqliteStore(dir_ / "b.db");
    setup_ = testing::AddSampleSetup(*source_, 3, "station A");
    image_ = source_->PutImage(testing::RandomBytes(rng_, 128));
    map_ = testing::MakeSampleMap(setup_, rng_, 4, 20, {image_});
    map_.id = source_->SaveMap(map_);
  }
  testing::TempDir dir_;
  std::mt19937_64 rng_{99};
  std::unique_ptr<Store> source_;
  std::unique_ptr<Store> target_;
  testing::SampleSetup setup_;
  ImageHash image_;
  MapRecord map_;
};

TEST_F(MapExchangeTest, ExportImportIntoAnotherStoreKeepsEverything) {
  // Make the target's ids differ from the source's.
  target_->AddMarker({MarkerId(), "fpm", 1, 20.0});
  target_->AddWorkstation({WorkstationId(), "elsewhere", "", TimePoint{}});
  const std::string json = ExportMapJson(*source_, map_.id);
  const MapImportResult result = ImportMapJson(*target_, json, "map.json");
  EXPECT_TRUE(result.created_workstation);
  EXPECT_TRUE(result.created_object_model);
  EXPECT_EQ(result.created_markers, 3);
  EXPECT_EQ(result.dropped_image_references, 20);  // the image is not in the target store
  const auto back = target_->Map(result.map);
  ASSERT_TRUE(back);
  EXPECT_EQ(target_->Workstation(back->workstation)->name, "station A");
  EXPECT_EQ(target_->CadModel(back->object_model)->content_hash,
            source_->CadModel(setup_.model)->content_hash);
  ASSERT_EQ(back->observations.size(), map_.observations.size());
  for (std::size_t i = 0; i < map_.observations.size(); ++i) {
    const auto& o = map_.observations[i];
    const auto& b = back->observations[i];
    EXPECT_EQ(o.marker.IsValid(), b.marker.IsValid());
    if (o.marker.IsValid()) {
      EXPECT_EQ(source_->Marker(o.marker)->code, target_->Marker(b.marker)->code);
    }
    // JSON numbers round-trip doubles exactly (nlohmann writes 17 significant digits).
    EXPECT_EQ(o.camera_from_target.matrix(), b.camera_from_target.matrix());
    EXPECT_EQ(o.rejection_reason, b.rejection_reason);
    EXPECT_TRUE(b.image.empty());
  }
  EXPECT_EQ(back->quality.rms_translation_mm, map_.quality.rms_translation_mm);
  EXPECT_EQ(back->created, map_.created);
  EXPECT_EQ(back->markers.size(), 3u);
}

TEST_F(MapExchangeTest, ImportIntoTheSameStoreReusesRecordsAndImages) {
  const MapImportResult result =
      ImportMapJson(*source_, ExportMapJson(*source_, map_.id), "map.json");
  EXPECT_FALSE(result.created_workstation);
  EXPECT_FALSE(result.created_object_model);
  EXPECT_EQ(result.created_markers, 0);
  EXPECT_EQ(result.dropped_image_references, 0);
  MapRecord expected = map_;
  testing::ExpectSameMap(expected, *source_->Map(result.map));
}

TEST_F(MapExchangeTest, Schema2FieldsTravelExactly) {
  const ImageHash right = source_->PutImage(testing::RandomBytes(rng_, 128));
  MapRecord map = testing::MakeSampleMap(setup_, rng_, 4, 40, {image_});
  testing::AddSchema2Fields(map, rng_, {image_, right});
  map.id = source_->SaveMap(map);
  const MapImportResult same = ImportMapJson(*source_, ExportMapJson(*source_, map.id), "map.json");
  EXPECT_EQ(same.dropped_image_references, 0);
  testing::ExpectSameMap(map, *source_->Map(same.map));  // covariances bit for bit
  // Into another store: the right images are dropped like the left ones.
  const MapImportResult other =
      ImportMapJson(*target_, ExportMapJson(*source_, map.id), "map.json");
  EXPECT_EQ(other.dropped_image_references, 80);
  const auto back = target_->Map(other.map);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->method, RelationMethod::kJoint);
  ASSERT_EQ(back->markers.size(), map.markers.size());
  EXPECT_EQ(back->markers[0].covariance, source_->Map(map.id)->markers[0].covariance);
}

TEST_F(MapExchangeTest, MarkerToMarkerFrameTravelsByTypeAndCode) {
  MapRecord map = testing::MakeSampleMap(setup_, rng_, 3, 12);
  map.kind = MapKind::kMarkerToMarker;
  map.object_model = CadModelId();
  map.virtual_frame_markers = {setup_.markers[2], setup_.markers[1]};
  map.id = source_->SaveMap(map);
  target_->AddMarker({MarkerId(), "fpm", 1, 20.0});  // shift the target's ids
  const auto back =
      target_->Map(ImportMapJson(*target_, ExportMapJson(*source_, map.id), "map.json").map);
  ASSERT_TRUE(back);
  ASSERT_EQ(back->virtual_frame_markers.size(), 2u);
  EXPECT_EQ(target_->Marker(back->virtual_frame_markers[0])->code, setup_.codes[2]);
  EXPECT_EQ(target_->Marker(back->virtual_frame_markers[1])->code, setup_.codes[1]);
  EXPECT_FALSE(back->object_model.IsValid());
}

TEST_F(MapExchangeTest, Version1DocumentsImportWithDefaults) {
  auto doc = nlohmann::json::parse(ExportMapJson(*source_, map_.id));
  // A version 1 document, as `db export-map` wrote it before schema 2.
  doc["format_version"] = 1;
  for (const char* key : {"method", "reference_marker", "virtual_frame_markers"}) {
    doc["map"].erase(key);
  }
  for (auto& marker : doc["markers"]) {
    for (const char* key :
         {"method", "covariance", "max_translation_mm", "max_rotation_deg", "view_count"}) {
      marker.erase(key);
    }
  }
  for (auto& observation : doc["observations"]) {
    for (const char* key : {"grab_index", "rejection_rule", "technician_note", "right_image"}) {
      observation.erase(key);
    }
  }
  const MapImportResult result = ImportMapJson(*source_, doc.dump(), "old.json");
  testing::ExpectSameMap(map_, *source_->Map(result.map));  // map_ has the defaults
}

TEST_F(MapExchangeTest, BrokenDocumentsNameTheField) {
  const nlohmann::json good = nlohmann::json::parse(ExportMapJson(*source_, map_.id));
  EXPECT_NE(ImportError(*target_, "{not json").find("map.json: (document): not valid JSON"),
            std::string::npos);
  auto doc = good;
  doc["format"] = "other";
  EXPECT_NE(ImportError(*target_, doc.dump()).find("format: expected \"waymark-map\""),
            std::string::npos);
  doc = good;
  doc["observations"][3].erase("camera_from_target");
  EXPECT_NE(ImportError(*target_, doc.dump()).find("observations[3].camera_from_target: missing"),
            std::string::npos);
  doc = good;
  doc["markers"][1]["marker_from_object"]["matrix"][0][0] = 2.0;
  EXPECT_NE(ImportError(*target_, doc.dump())
                .find("markers[1].marker_from_object.matrix: not a rigid transform"),
            std::string::npos);
  doc = good;
  doc["map"]["kind"] = "M2X";
  EXPECT_NE(ImportError(*target_, doc.dump()).find("map.kind: 'M2X'"), std::string::npos);
  doc = good;
  doc["map"]["quality"]["view_count"] = "ten";
  EXPECT_NE(ImportError(*target_, doc.dump()).find("map.quality.view_count: expected an integer"),
            std::string::npos);
  doc = good;
  doc["format_version"] = 3;
  EXPECT_NE(ImportError(*target_, doc.dump()).find("format_version: 3 is not supported"),
            std::string::npos);
  doc = good;
  doc["markers"][0].erase("covariance");
  EXPECT_NE(ImportError(*target_, doc.dump()).find("markers[0].covariance: missing"),
            std::string::npos);
  doc = good;
  doc["markers"][0]["covariance"] = {1.0, 2.0};
  EXPECT_NE(ImportError(*target_, doc.dump()).find("markers[0].covariance: expected null or 36"),
            std::string::npos);
  doc = good;
  doc["map"]["method"] = "median";
  EXPECT_NE(ImportError(*target_, doc.dump()).find("map.method: 'median'"), std::string::npos);
  // Nothing of the refused documents reached the store.
  EXPECT_EQ(target_->Info().maps, 0);
  EXPECT_EQ(target_->Workstations().size(), 0u);
}

TEST_F(MapExchangeTest, ImportIsAllOrNothing) {
  auto doc = nlohmann::json::parse(ExportMapJson(*source_, map_.id));
  target_->AddMarker({MarkerId(), "artm-m", 101, 55.0});  // same marker, other size
  const std::string message = ImportError(*target_, doc.dump());
  EXPECT_NE(message.find("markers[1].marker.size_mm"), std::string::npos) << message;
  // The workstation and model created before the conflict were rolled back with it.
  EXPECT_EQ(target_->Workstations().size(), 0u);
  EXPECT_EQ(target_->Info().maps, 0);
  EXPECT_EQ(target_->Markers().size(), 1u);
}

TEST_F(MapExchangeTest, UnknownMapCannotBeExported) {
  EXPECT_THROW(ExportMapJson(*source_, MapId(12345)), std::invalid_argument);
}

}  // namespace
}  // namespace waymark::store

// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/store/store_test_util.h"

#include <sqlite3.h>
#include <stdlib.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <tuple>

#include "engine/store/content_hash.h"

namespace waymark::store::testing {

TempDir::TempDir() {
  std::string pattern = (std::filesystem::temp_directory_path() / "waymark-store-XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
  path_ = pattern;
}

TempDir::~TempDir() {
  std::error_code ignored;
  std::filesystem::remove_all(path_, ignored);
}

Pose RandomPose(std::mt19937_64& rng, Frame target, Frame source) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> t(-0.5, 0.5);
  const Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return Pose(q.normalized().toRotationMatrix(), Eigen::Vector3d(t(rng), t(rng), t(rng)), target,
              source);
}

std::vector<std::uint8_t> RandomBytes(std::mt19937_64& rng, std::size_t size) {
  std::vector<std::uint8_t> bytes(size);
  for (auto& b : bytes) b = static_cast<std::uint8_t>(rng());
  return bytes;
}

SampleSetup AddSampleSetup(Store& store, int marker_count, const std::string& name) {
  SampleSetup setup;
  setup.workstation = store.AddWorkstation({WorkstationId(), name, "test station", TimePoint{}});
  setup.model = store.AddCadModel(
      {CadModelId(), Sha256Hex(name + " model"), "part.stl", LengthUnit::kMillimetre, "part"});
  for (int i = 0; i < marker_count; ++i) {
    const std::int64_t code = 100 + i;
    const auto existing = store.MarkerByCode("artm-m", code);
    setup.markers.push_back(existing ? existing->id
                                     : store.AddMarker({MarkerId(), "artm-m", code, 40.0}));
    setup.codes.push_back(code);
  }
  return setup;
}

MapRecord MakeSampleMap(const SampleSetup& setup, std::mt19937_64& rng, int view_count,
                        int observation_count, const std::vector<ImageHash>& images) {
  std::uniform_real_distribution<double> metric(0.01, 2.0);
  MapRecord map;
  map.workstation = setup.workstation;
  map.kind = MapKind::kMarkerToObject;
  map.object_model = setup.model;
  map.name = "map " + std::to_string(rng() % 100000);
  map.created = TimePoint(std::chrono::microseconds(1'700'000'000'000'000LL +
                                                    static_cast<std::int64_t>(rng() % 1000000000)));
  map.quality = {view_count, view_count - 1, metric(rng), metric(rng), metric(rng), metric(rng)};
  for (std::size_t i = 0; i < setup.markers.size(); ++i) {
    MapMarkerRecord marker;
    marker.marker = setup.markers[i];
    marker.marker_from_object =
        RandomPose(rng, Frame::Marker(static_cast<int>(setup.codes[i])), Frame::Object());
    marker.spread_translation_mm = metric(rng);  // (in this order: the v1 fixture's draws)
    marker.spread_rotation_deg = metric(rng);
    marker.observation_count = observation_count / 5;
    map.markers.push_back(marker);
  }
  const int targets = static_cast<int>(setup.markers.size()) + 1;
  for (int i = 0; i < observation_count; ++i) {
    MapObservationRecord observation;
    observation.view_index = i % view_count;
    const int target = i % targets;
    const bool object = target == targets - 1;
    if (!object) observation.marker = setup.markers[target];
    observation.camera_from_target =
        RandomPose(rng, Frame::Camera(),
                   object ? Frame::Object() : Frame::Marker(static_cast<int>(setup.codes[target])));
    observation.accepted = i % 7 != 3;
    if (!observation.accepted) observation.rejection_reason = "disagrees with the map by 3.2 mm";
    if (!images.empty()) observation.image = images[observation.view_index % images.size()];
    map.observations.push_back(observation);
  }
  return map;
}

void AddSchema2Fields(MapRecord& map, std::mt19937_64& rng, const std::vector<ImageHash>& images) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  map.method = RelationMethod::kJoint;
  const std::size_t relations = map.markers.size();
  for (std::size_t i = 0; i < relations; ++i) {
    MapMarkerRecord& joint = map.markers[i];
    joint.method = RelationMethod::kJoint;
    // A symmetric positive definite 6x6 of tiny variances (rad², m²): A Aᵀ.
    Covariance6 a{}, c{};
    for (double& v : a) v = 1e-4 * u(rng);
    for (int r = 0; r < 6; ++r) {
      for (int k = 0; k < 6; ++k) {
        double sum = 0.0;
        for (int j = 0; j < 6; ++j) sum += a[6 * r + j] * a[6 * k + j];
        c[6 * r + k] = sum;
      }
    }
    joint.covariance = c;
    joint.view_count = 3 + static_cast<int>(i);
    joint.max_translation_mm = 0.1 + std::abs(u(rng));
    joint.max_rotation_deg = 0.01 + std::abs(u(rng));
    MapMarkerRecord view_mean = joint;  // the Eq. 52 relation kept beside it
    view_mean.method = RelationMethod::kViewMean;
    view_mean.marker_from_object =
        RandomPose(rng, joint.marker_from_object.target(), joint.marker_from_object.source());
    map.markers.push_back(view_mean);
  }
  for (std::size_t i = 0; i < map.observations.size(); ++i) {
    MapObservationRecord& o = map.observations[i];
    o.grab_index = static_cast<int>(i % 5);
    if (!o.accepted) {
      o.rejection_rule = i % 2 == 0 ? "inconsistent_view" : "technician";
      o.technician_note = "glare on the left image";
    } else if (i % 11 == 5) {
      o.rejection_rule = "low_edge_support";  // proposed, overridden by the technician
      o.technician_note = "edges fine at a closer look";
    }
    if (!images.empty()) o.right_image = images[(o.view_index + 1) % images.size()];
  }
}

StereoCalibrationRecord MakeStereoCalibration(CameraRigId rig, std::mt19937_64& rng, int view_count,
                                              TimePoint created) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  StereoCalibrationRecord record;
  record.rig = rig;
  record.created = created;
  for (CameraParameters* camera : {&record.left, &record.right}) {
    camera->width_px = 2560;
    camera->height_px = 2048;
    camera->camera_matrix = {
        2500 + u(rng), 0, 1280 + u(rng), 0, 2500 + u(rng), 1024 + u(rng), 0, 0, 1};
    camera->distortion = {-0.1 * u(rng), 0.05 * u(rng), 1e-4 * u(rng), -1e-4 * u(rng), u(rng)};
  }
  record.right_from_left = RandomPose(rng, Frame::RightCamera(), Frame::Camera());
  record.rms_px = 0.1 + u(rng);
  record.epipolar_rms_px = 0.05 + u(rng);
  record.notes = "plate 9x7, 20 mm";
  for (int v = 0; v < view_count; ++v) {
    StereoViewRecord view;
    view.view_index = v;
    view.rms_px = u(rng);
    view.accepted = v % 4 != 1;
    if (!view.accepted) view.rejection_reason = "plate partly outside the right image";
    record.views.push_back(view);
  }
  return record;
}

HandEyeCalibrationRecord MakeHandEyeCalibration(RobotId robot, CameraRigId rig,
                                                std::mt19937_64& rng, int view_count,
                                                TimePoint created) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  HandEyeCalibrationRecord record;
  record.robot = robot;
  record.rig = rig;
  record.created = created;
  record.flange_from_camera = RandomPose(rng, Frame::Flange(), Frame::Camera());
  record.method = "park-martin";
  record.translation_rms_mm = u(rng);
  record.rotation_rms_deg = u(rng);
  for (int v = 0; v < view_count; ++v) {
    HandEyeViewRecord view;
    view.view_index = v;
    view.base_from_flange = RandomPose(rng, Frame::Base(), Frame::Flange());
    view.camera_from_plate = RandomPose(rng, Frame::Camera(), Frame::Plate());
    view.accepted = v != 2;
    if (!view.accepted) view.rejection_reason = "rotation between stations below 10 deg";
    record.views.push_back(view);
  }
  return record;
}

void ExpectSamePose(const Pose& expected, const Pose& actual, const std::string& what) {
  EXPECT_EQ(expected.matrix(), actual.matrix()) << what;
  if (expected.target().IsSpecified()) {
    EXPECT_EQ(expected.target(), actual.target()) << what;
  }
  if (expected.source().IsSpecified()) {
    EXPECT_EQ(expected.source(), actual.source()) << what;
  }
}

void ExpectSameMap(const MapRecord& expected, const MapRecord& actual) {
  EXPECT_EQ(expected.workstation, actual.workstation);
  EXPECT_EQ(expected.kind, actual.kind);
  EXPECT_EQ(expected.object_model, actual.object_model);
  EXPECT_EQ(expected.name, actual.name);
  EXPECT_EQ(expected.created, actual.created);
  EXPECT_EQ(expected.status, actual.status);
  EXPECT_EQ(expected.quality.view_count, actual.quality.view_count);
  EXPECT_EQ(expected.quality.accepted_view_count, actual.quality.accepted_view_count);
  EXPECT_EQ(expected.quality.rms_translation_mm, actual.quality.rms_translation_mm);
  EXPECT_EQ(expected.quality.rms_rotation_deg, actual.quality.rms_rotation_deg);
  EXPECT_EQ(expected.quality.max_spread_translation_mm, actual.quality.max_spread_translation_mm);
  EXPECT_EQ(expected.quality.max_spread_rotation_deg, actual.quality.max_spread_rotation_deg);
  EXPECT_EQ(expected.method, actual.method);
  EXPECT_EQ(expected.reference_marker, actual.reference_marker);
  EXPECT_EQ(expected.virtual_frame_markers, actual.virtual_frame_markers);
  // Read back: the map's own method first, then by method and marker id.
  auto markers = expected.markers;
  const auto order = [&expected](const MapMarkerRecord& m) {
    return std::tuple(m.method != expected.method, ToString(m.method), m.marker);
  };
  std::sort(markers.begin(), markers.end(),
            [&order](const auto& a, const auto& b) { return order(a) < order(b); });
  ASSERT_EQ(markers.size(), actual.markers.size());
  for (std::size_t i = 0; i < markers.size(); ++i) {
    EXPECT_EQ(markers[i].marker, actual.markers[i].marker);
    EXPECT_EQ(markers[i].method, actual.markers[i].method);
    ExpectSamePose(markers[i].marker_from_object, actual.markers[i].marker_from_object,
                   "markers[" + std::to_string(i) + "]");
    EXPECT_EQ(markers[i].spread_translation_mm, actual.markers[i].spread_translation_mm);
    EXPECT_EQ(markers[i].spread_rotation_deg, actual.markers[i].spread_rotation_deg);
    EXPECT_EQ(markers[i].observation_count, actual.markers[i].observation_count);
    EXPECT_EQ(markers[i].covariance, actual.markers[i].covariance);  // bit for bit
    EXPECT_EQ(markers[i].view_count, actual.markers[i].view_count);
    EXPECT_EQ(markers[i].max_translation_mm, actual.markers[i].max_translation_mm);
    EXPECT_EQ(markers[i].max_rotation_deg, actual.markers[i].max_rotation_deg);
  }
  ASSERT_EQ(expected.observations.size(), actual.observations.size());
  for (std::size_t i = 0; i < expected.observations.size(); ++i) {
    const auto& e = expected.observations[i];
    const auto& a = actual.observations[i];
    EXPECT_EQ(e.view_index, a.view_index);
    EXPECT_EQ(e.marker, a.marker);
    ExpectSamePose(e.camera_from_target, a.camera_from_target,
                   "observations[" + std::to_string(i) + "]");
    EXPECT_EQ(e.accepted, a.accepted);
    EXPECT_EQ(e.rejection_reason, a.rejection_reason);
    EXPECT_EQ(e.image, a.image);
    EXPECT_EQ(e.grab_index, a.grab_index);
    EXPECT_EQ(e.rejection_rule, a.rejection_rule);
    EXPECT_EQ(e.technician_note, a.technician_note);
    EXPECT_EQ(e.right_image, a.right_image);
  }
}

void ExpectSameStereo(const StereoCalibrationRecord& expected,
                      const StereoCalibrationRecord& actual) {
  EXPECT_EQ(expected.rig, actual.rig);
  EXPECT_EQ(expected.created, actual.created);
  for (const auto& [e, a] :
       {std::pair{&expected.left, &actual.left}, std::pair{&expected.right, &actual.right}}) {
    EXPECT_EQ(e->width_px, a->width_px);
    EXPECT_EQ(e->height_px, a->height_px);
    EXPECT_EQ(e->camera_matrix, a->camera_matrix);
    EXPECT_EQ(e->distortion, a->distortion);
  }
  ExpectSamePose(expected.right_from_left, actual.right_from_left, "right_from_left");
  EXPECT_EQ(expected.rms_px, actual.rms_px);
  EXPECT_EQ(expected.epipolar_rms_px, actual.epipolar_rms_px);
  EXPECT_EQ(expected.notes, actual.notes);
  ASSERT_EQ(expected.views.size(), actual.views.size());
  for (std::size_t i = 0; i < expected.views.size(); ++i) {
    EXPECT_EQ(expected.views[i].view_index, actual.views[i].view_index);
    EXPECT_EQ(expected.views[i].left_image, actual.views[i].left_image);
    EXPECT_EQ(expected.views[i].right_image, actual.views[i].right_image);
    EXPECT_EQ(expected.views[i].rms_px, actual.views[i].rms_px);
    EXPECT_EQ(expected.views[i].accepted, actual.views[i].accepted);
    EXPECT_EQ(expected.views[i].rejection_reason, actual.views[i].rejection_reason);
  }
}

void ExpectSameHandEye(const HandEyeCalibrationRecord& expected,
                       const HandEyeCalibrationRecord& actual) {
  EXPECT_EQ(expected.robot, actual.robot);
  EXPECT_EQ(expected.rig, actual.rig);
  EXPECT_EQ(expected.created, actual.created);
  ExpectSamePose(expected.flange_from_camera, actual.flange_from_camera, "flange_from_camera");
  EXPECT_EQ(expected.method, actual.method);
  EXPECT_EQ(expected.translation_rms_mm, actual.translation_rms_mm);
  EXPECT_EQ(expected.rotation_rms_deg, actual.rotation_rms_deg);
  EXPECT_EQ(expected.kinematics_json, actual.kinematics_json);
  ASSERT_EQ(expected.views.size(), actual.views.size());
  for (std::size_t i = 0; i < expected.views.size(); ++i) {
    EXPECT_EQ(expected.views[i].view_index, actual.views[i].view_index);
    ExpectSamePose(expected.views[i].base_from_flange, actual.views[i].base_from_flange, "bff");
    ExpectSamePose(expected.views[i].camera_from_plate, actual.views[i].camera_from_plate, "cfp");
    EXPECT_EQ(expected.views[i].image, actual.views[i].image);
    EXPECT_EQ(expected.views[i].accepted, actual.views[i].accepted);
    EXPECT_EQ(expected.views[i].rejection_reason, actual.views[i].rejection_reason);
  }
}

namespace {
struct RawDb {
  explicit RawDb(const std::filesystem::path& file) {
    if (sqlite3_open_v2(file.c_str(), &db, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK) {
      throw std::runtime_error("cannot open " + file.string());
    }
  }
  ~RawDb() { sqlite3_close(db); }
  sqlite3* db = nullptr;
};
}  // namespace

void ExecuteRaw(const std::filesystem::path& database, const std::string& sql) {
  RawDb raw(database);
  char* message = nullptr;
  if (sqlite3_exec(raw.db, sql.c_str(), nullptr, nullptr, &message) != SQLITE_OK) {
    const std::string text = message ? message : "?";
    sqlite3_free(message);
    throw std::runtime_error("raw SQL failed: " + text);
  }
}

std::int64_t QueryRawInteger(const std::filesystem::path& database, const std::string& sql) {
  RawDb raw(database);
  sqlite3_stmt* statement = nullptr;
  if (sqlite3_prepare_v2(raw.db, sql.c_str(), -1, &statement, nullptr) != SQLITE_OK) {
    throw std::runtime_error(std::string("raw prepare failed: ") + sqlite3_errmsg(raw.db));
  }
  std::int64_t value = -1;
  if (sqlite3_step(statement) == SQLITE_ROW) value = sqlite3_column_int64(statement, 0);
  sqlite3_finalize(statement);
  return value;
}

std::vector<std::uint8_t> ReadFileBytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace waymark::store::testing

// SPDX-License-Identifier: GPL-3.0-or-later
// JSON export and import of maps (format "waymark-map", version 2; version 1 documents are read
// with the defaults of the fields version 2 added).
#include "engine/store/map_exchange.h"

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>

#include "engine/core/errors.h"

namespace waymark::store {
namespace {

using nlohmann::json;

constexpr int kFormatVersion = 2;

json PoseToJson(const Pose& pose) {
  const Eigen::Matrix4d m = pose.matrix();
  json rows = json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  const Vector6d readable = pose.ToXyzMmEulerDeg();
  return {{"matrix", rows},
          {"xyz_mm_abg_deg",
           {readable[0], readable[1], readable[2], readable[3], readable[4], readable[5]}}};
}

class Reader {
 public:
  explicit Reader(std::string_view source) : source_(source) {}

  [[noreturn]] void Fail(const std::string& path, const std::string& what) const {
    ThrowInvalidArgument(std::string(source_) + ": " + path + ": " + what);
  }

  const json& Field(const json& object, const std::string& path, const char* key) const {
    if (!object.is_object()) Fail(path, "expected a JSON object");
    const auto it = object.find(key);
    if (it == object.end()) Fail(Join(path, key), "missing (required)");
    return *it;
  }
  std::string Text(const json& object, const std::string& path, const char* key) const {
    const json& value = Field(object, path, key);
    if (!value.is_string()) Fail(Join(path, key), "expected a string, found " + value.dump());
    return value.get<std::string>();
  }
  double Number(const json& object, const std::string& path, const char* key) const {
    const json& value = Field(object, path, key);
    if (!value.is_number() || !std::isfinite(value.get<double>())) {
      Fail(Join(path, key), "expected a finite number, found " + value.dump());
    }
    return value.get<double>();
  }
  std::int64_t Integer(const json& object, const std::string& path, const char* key) const {
    const json& value = Field(object, path, key);
    if (!value.is_number_integer())
      Fail(Join(path, key), "expected an integer, found " + value.dump());
    return value.get<std::int64_t>();
  }
  bool Boolean(const json& object, const std::string& path, const char* key) const {
    const json& value = Field(object, path, key);
    if (!value.is_boolean()) Fail(Join(path, key), "expected true or false, found " + value.dump());
    return value.get<bool>();
  }
  const json& Array(const json& object, const std::string& path, const char* key) const {
    const json& value = Field(object, path, key);
    if (!value.is_array()) Fail(Join(path, key), "expected an array");
    return value;
  }
  Pose PoseField(const json& object, const std::string& path, const char* key, Frame target,
                 Frame source) const {
    const std::string pose_path = Join(path, key);
    const json& matrix = Array(Field(object, path, key), pose_path, "matrix");
    const std::string matrix_path = pose_path + ".matrix";
    if (matrix.size() != 4) Fail(matrix_path, "expected 4 rows of 4 numbers");
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r) {
      if (!matrix[r].is_array() || matrix[r].size() != 4) {
        Fail(matrix_path, "expected 4 rows of 4 numbers");
      }
      for (int c = 0; c < 4; ++c) {
        if (!matrix[r][c].is_number()) Fail(matrix_path, "expected numbers");
        m(r, c) = matrix[r][c].get<double>();
      }
    }
    if (m.row(3) != Eigen::RowVector4d(0, 0, 0, 1)) Fail(matrix_path, "last row must be 0 0 0 1");
    try {
      return Pose(m.topLeftCorner<3, 3>(), m.topRightCorner<3, 1>(), target, source);
    } catch (const std::invalid_argument& error) {
      Fail(matrix_path, std::string("not a rigid transform (") + error.what() + ")");
    }
  }

  static std::string Join(const std::string& path, const char* key) {
    return path.empty() ? std::string(key) : path + "." + key;
  }

 private:
  std::string_view source_;
};

}  // namespace

std::string ExportMapJson(Store& store, MapId id) {
  const auto map = store.Map(id);
  Require(map.has_value(), "no map with id " + std::to_string(id.value()));
  const auto workstation = store.Workstation(map->workstation);
  json document;
  document["format"] = "waymark-map";
  document["format_version"] = kFormatVersion;
  document["workstation"] = {{"name", workstation->name},
                             {"description", workstation->description}};
  if (map->object_model.IsValid()) {
    const auto model = store.CadModel(map->object_model);
    document["object_model"] = {{"content_hash", model->content_hash},
                                {"file_name", model->file_name},
                                {"units", std::string(ToString(model->units))},
                                {"name", model->name}};
  } else {
    document["object_model"] = nullptr;
  }
  const MapQuality& q = map->quality;
  auto marker_json = [&store](MarkerId marker_id) {
    const auto marker = store.Marker(marker_id);
    return json{{"type", marker->type}, {"code", marker->code}, {"size_mm", marker->size_mm}};
  };
  json frame_markers = json::array();
  for (const MarkerId marker : map->virtual_frame_markers) {
    frame_markers.push_back(marker_json(marker));
  }
  document["map"] = {
      {"name", map->name},
      {"method", std::string(ToString(map->method))},
      {"reference_marker",
       map->reference_marker.IsValid() ? marker_json(map->reference_marker) : json()},
      {"virtual_frame_markers", frame_markers},
      {"kind", std::string(ToString(map->kind))},
      {"status", std::string(ToString(map->status))},
      {"created_utc", FormatUtc(map->created)},
      {"quality",
       {{"view_count", q.view_count},
        {"accepted_view_count", q.accepted_view_count},
        {"rms_translation_mm", q.rms_translation_mm},
        {"rms_rotation_deg", q.rms_rotation_deg},
        {"max_spread_translation_mm", q.max_spread_translation_mm},
        {"max_spread_rotation_deg", q.max_spread_rotation_deg}}}};
  json markers = json::array();
  for (const auto& marker : map->markers) {
    markers.push_back({{"marker", marker_json(marker.marker)},
                       {"method", std::string(ToString(marker.method))},
                       {"marker_from_object", PoseToJson(marker.marker_from_object)},
                       {"covariance", marker.covariance ? json(*marker.covariance) : json()},
                       {"spread_translation_mm", marker.spread_translation_mm},
                       {"spread_rotation_deg", marker.spread_rotation_deg},
                       {"max_translation_mm", marker.max_translation_mm},
                       {"max_rotation_deg", marker.max_rotation_deg},
                       {"view_count", marker.view_count},
                       {"observation_count", marker.observation_count}});
  }
  document["markers"] = markers;
  json observations = json::array();
  for (const auto& observation : map->observations) {
    observations.push_back(
        {{"view_index", observation.view_index},
         {"grab_index", observation.grab_index},
         {"marker", observation.marker.IsValid() ? marker_json(observation.marker) : json()},
         {"camera_from_target", PoseToJson(observation.camera_from_target)},
         {"accepted", observation.accepted},
         {"rejection_reason", observation.rejection_reason},
         {"rejection_rule", observation.rejection_rule},
         {"technician_note", observation.technician_note},
         {"image", observation.image},
         {"right_image", observation.right_image}});
  }
  document["observations"] = observations;
  return document.dump(2);
}

MapImportResult ImportMapJson(Store& store, std::string_view text, std::string_view source_name) {
  const Reader in(source_name);
  json document;
  try {
    document = json::parse(text);
  } catch (const json::parse_error& error) {
    in.Fail("(document)", std::string("not valid JSON: ") + error.what());
  }
  if (in.Text(document, "", "format") != "waymark-map") {
    in.Fail("format", "expected \"waymark-map\"");
  }
  const std::int64_t version = in.Integer(document, "", "format_version");
  if (version < 1 || version > kFormatVersion) {
    in.Fail("format_version", std::to_string(version) + " is not supported (expected 1 to " +
                                  std::to_string(kFormatVersion) + ")");
  }
  // Fields added by version 2 are required in version 2 documents, absent (defaults) in 1.
  const bool v2 = version >= 2;
  // Parse everything before touching the store.
  const json& station_json = in.Field(document, "", "workstation");
  WorkstationRecord station;
  station.name = in.Text(station_json, "workstation", "name");
  station.description = in.Text(station_json, "workstation", "description");

  const json& map_json = in.Field(document, "", "map");
  MapRecord map;
  map.name = in.Text(map_json, "map", "name");
  const std::string kind = in.Text(map_json, "map", "kind");
  if (kind != "M2O" && kind != "M2M") in.Fail("map.kind", "'" + kind + "': expected M2O or M2M");
  map.kind = kind == "M2M" ? MapKind::kMarkerToMarker : MapKind::kMarkerToObject;
  const std::string status = in.Text(map_json, "map", "status");
  if (status != "active" && status != "archived") {
    in.Fail("map.status", "'" + status + "': expected active or archived");
  }
  map.status = status == "archived" ? MapStatus::kArchived : MapStatus::kActive;
  try {
    map.created = ParseUtc(in.Text(map_json, "map", "created_utc"));
  } catch (const std::invalid_argument& error) {
    in.Fail("map.created_utc", error.what());
  }
  const json& quality = in.Field(map_json, "map", "quality");
  map.quality.view_count = static_cast<int>(in.Integer(quality, "map.quality", "view_count"));
  map.quality.accepted_view_count =
      static_cast<int>(in.Integer(quality, "map.quality", "accepted_view_count"));
  map.quality.rms_translation_mm = in.Number(quality, "map.quality", "rms_translation_mm");
  map.quality.rms_rotation_deg = in.Number(quality, "map.quality", "rms_rotation_deg");
  map.quality.max_spread_translation_mm =
      in.Number(quality, "map.quality", "max_spread_translation_mm");
  map.quality.max_spread_rotation_deg =
      in.Number(quality, "map.quality", "max_spread_rotation_deg");

  if (v2) {
    const std::string method = in.Text(map_json, "map", "method");
    const auto parsed = ParseRelationMethod(method);
    if (!parsed) in.Fail("map.method", "'" + method + "': expected view-mean or joint");
    map.method = *parsed;
  }

  std::optional<CadModelRecord> model;
  const json& model_json = in.Field(document, "", "object_model");
  if (!model_json.is_null()) {
    model.emplace();
    model->content_hash = in.Text(model_json, "object_model", "content_hash");
    model->file_name = in.Text(model_json, "object_model", "file_name");
    const std::string units = in.Text(model_json, "object_model", "units");
    if (units != "mm" && units != "m") in.Fail("object_model.units", "expected mm or m");
    model->units = units == "m" ? LengthUnit::kMetre : LengthUnit::kMillimetre;
    model->name = in.Text(model_json, "object_model", "name");
  }

  struct MarkerKey {
    std::string type;
    std::int64_t code;
    double size_mm;
  };
  auto read_marker = [&in](const json& value, const std::string& path) {
    return MarkerKey{in.Text(value, path, "type"), in.Integer(value, path, "code"),
                     in.Number(value, path, "size_mm")};
  };
  std::optional<MarkerKey> reference_key;
  std::vector<MarkerKey> frame_keys;
  if (v2) {
    const json& reference = in.Field(map_json, "map", "reference_marker");
    if (!reference.is_null()) reference_key = read_marker(reference, "map.reference_marker");
    const json& frame = in.Array(map_json, "map", "virtual_frame_markers");
    for (std::size_t i = 0; i < frame.size(); ++i) {
      frame_keys.push_back(
          read_marker(frame[i], "map.virtual_frame_markers[" + std::to_string(i) + "]"));
    }
  }
  std::vector<MarkerKey> marker_keys;
  const json& markers = in.Array(document, "", "markers");
  for (std::size_t i = 0; i < markers.size(); ++i) {
    const std::string path = "markers[" + std::to_string(i) + "]";
    const MarkerKey key = read_marker(in.Field(markers[i], path, "marker"), path + ".marker");
    MapMarkerRecord marker;
    marker.marker_from_object = in.PoseField(markers[i], path, "marker_from_object",
                                             Frame::Unspecified(), Frame::Unspecified());
    marker.spread_translation_mm = in.Number(markers[i], path, "spread_translation_mm");
    marker.spread_rotation_deg = in.Number(markers[i], path, "spread_rotation_deg");
    marker.observation_count = static_cast<int>(in.Integer(markers[i], path, "observation_count"));
    if (v2) {
      const std::string method = in.Text(markers[i], path, "method");
      const auto parsed = ParseRelationMethod(method);
      if (!parsed) in.Fail(path + ".method", "'" + method + "': expected view-mean or joint");
      marker.method = *parsed;
      const json& covariance = in.Field(markers[i], path, "covariance");
      if (!covariance.is_null()) {
        if (!covariance.is_array() || covariance.size() != 36) {
          in.Fail(path + ".covariance", "expected null or 36 numbers (6x6, row-major)");
        }
        Covariance6 values{};
        for (std::size_t k = 0; k < 36; ++k) {
          if (!covariance[k].is_number()) in.Fail(path + ".covariance", "expected numbers");
          values[k] = covariance[k].get<double>();
        }
        marker.covariance = values;
      }
      marker.max_translation_mm = in.Number(markers[i], path, "max_translation_mm");
      marker.max_rotation_deg = in.Number(markers[i], path, "max_rotation_deg");
      marker.view_count = static_cast<int>(in.Integer(markers[i], path, "view_count"));
    }
    marker_keys.push_back(key);
    map.markers.push_back(marker);
  }
  std::vector<std::optional<MarkerKey>> observation_keys;
  const json& observations = in.Array(document, "", "observations");
  for (std::size_t i = 0; i < observations.size(); ++i) {
    const std::string path = "observations[" + std::to_string(i) + "]";
    const json& marker = in.Field(observations[i], path, "marker");
    observation_keys.push_back(
        marker.is_null() ? std::nullopt : std::optional(read_marker(marker, path + ".marker")));
    MapObservationRecord observation;
    observation.view_index = static_cast<int>(in.Integer(observations[i], path, "view_index"));
    observation.camera_from_target = in.PoseField(observations[i], path, "camera_from_target",
                                                  Frame::Unspecified(), Frame::Unspecified());
    observation.accepted = in.Boolean(observations[i], path, "accepted");
    observation.rejection_reason = in.Text(observations[i], path, "rejection_reason");
    observation.image = in.Text(observations[i], path, "image");
    if (v2) {
      observation.grab_index = static_cast<int>(in.Integer(observations[i], path, "grab_index"));
      observation.rejection_rule = in.Text(observations[i], path, "rejection_rule");
      observation.technician_note = in.Text(observations[i], path, "technician_note");
      observation.right_image = in.Text(observations[i], path, "right_image");
    }
    map.observations.push_back(observation);
  }

  MapImportResult result;
  store.Atomically([&] {
    auto existing_station = store.WorkstationByName(station.name);
    if (existing_station) {
      map.workstation = existing_station->id;
    } else {
      map.workstation = store.AddWorkstation(station);
      result.created_workstation = true;
    }
    if (model) {
      auto existing_model = store.CadModelByHash(model->content_hash);
      if (existing_model) {
        map.object_model = existing_model->id;
      } else {
        map.object_model = store.AddCadModel(*model);
        result.created_object_model = true;
      }
    }
    auto resolve = [&](const MarkerKey& key, const std::string& path) {
      auto existing = store.MarkerByCode(key.type, key.code);
      if (existing) {
        if (std::abs(existing->size_mm - key.size_mm) > 1e-9) {
          in.Fail(path + ".size_mm", std::to_string(key.size_mm) + " mm, but marker " + key.type +
                                         " " + std::to_string(key.code) + " is stored with " +
                                         std::to_string(existing->size_mm) + " mm");
        }
        return existing->id;
      }
      ++result.created_markers;
      return store.AddMarker(MarkerRecord{MarkerId(), key.type, key.code, key.size_mm});
    };
    for (std::size_t i = 0; i < map.markers.size(); ++i) {
      map.markers[i].marker = resolve(marker_keys[i], "markers[" + std::to_string(i) + "].marker");
    }
    if (reference_key) map.reference_marker = resolve(*reference_key, "map.reference_marker");
    for (std::size_t i = 0; i < frame_keys.size(); ++i) {
      map.virtual_frame_markers.push_back(
          resolve(frame_keys[i], "map.virtual_frame_markers[" + std::to_string(i) + "]"));
    }
    std::map<ImageHash, bool> known_images;  // a view's images repeat over its observations
    auto keep_if_known = [&](ImageHash& image) {
      if (image.empty()) return;
      const auto cached = known_images.find(image);
      bool known = true;
      if (cached != known_images.end()) {
        known = cached->second;
      } else {
        try {
          store.ReadImage(image);
        } catch (const std::exception&) {
          known = false;
        }
        known_images[image] = known;
      }
      if (!known) {
        image.clear();
        ++result.dropped_image_references;
      }
    };
    for (std::size_t i = 0; i < map.observations.size(); ++i) {
      if (observation_keys[i]) {
        map.observations[i].marker =
            resolve(*observation_keys[i], "observations[" + std::to_string(i) + "].marker");
      }
      keep_if_known(map.observations[i].image);
      keep_if_known(map.observations[i].right_image);
    }
    try {
      result.map = store.SaveMap(map);
    } catch (const std::invalid_argument& error) {
      in.Fail("(map)", error.what());
    }
  });
  return result;
}

}  // namespace waymark::store

// SPDX-License-Identifier: GPL-3.0-or-later
// A built marker map into the store and back (issue 14): the relations of both methods with
// their covariances, every observation per view and grab with the decision behind it, the
// workstation's previous map archived in the same transaction.
#include "engine/workflows/map_store.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <iterator>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/store/content_hash.h"

namespace waymark::workflows {
namespace {

using mapping::MarkerKey;

store::MapKind StoreKind(mapping::MapKind kind) {
  return kind == mapping::MapKind::kMarkerToMarker ? store::MapKind::kMarkerToMarker
                                                   : store::MapKind::kMarkerToObject;
}
store::RelationMethod StoreMethod(mapping::RelationMethod method) {
  return method == mapping::RelationMethod::kJoint ? store::RelationMethod::kJoint
                                                   : store::RelationMethod::kViewMean;
}
mapping::RelationMethod MappingMethod(store::RelationMethod method) {
  return method == store::RelationMethod::kJoint ? mapping::RelationMethod::kJoint
                                                 : mapping::RelationMethod::kViewMean;
}

std::vector<std::uint8_t> ReadBytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    throw EnvironmentError(EnvironmentKind::kFileSystem,
                           "cannot read the map image " + file.string() + ": check the file");
  }
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::vector<std::uint8_t> EncodePng(const Image8& image) {
  const cv::Mat mat(image.height, image.width, CV_8UC1,
                    const_cast<std::uint8_t*>(image.pixels.data()));
  std::vector<std::uint8_t> bytes;
  if (!cv::imencode(".png", mat, bytes)) {
    throw EnvironmentError(EnvironmentKind::kFileSystem, "cannot encode a map view image as PNG");
  }
  return bytes;
}

// Rule ids as the store keeps them: lowercase letters, digits and _ . - (a detector's rule id
// already is; anything else becomes '_').
std::string RuleId(const std::string& rule) {
  std::string out;
  for (const char c : rule) {
    const auto u = static_cast<unsigned char>(c);
    if (std::isalnum(u) || c == '_' || c == '.' || c == '-') {
      out.push_back(static_cast<char>(std::tolower(u)));
    } else {
      out.push_back('_');
    }
  }
  return out;
}

store::Covariance6 RowMajor(const mapping::Matrix6d& m) {
  store::Covariance6 c{};
  for (int r = 0; r < 6; ++r) {
    for (int k = 0; k < 6; ++k) c[6 * r + k] = m(r, k);
  }
  return c;
}

// The decision on one view as the store keeps it.
struct ViewDecisionText {
  bool accepted = true;
  std::string rule;    // rejection_rule
  std::string reason;  // rejection_reason (rejected only)
  std::string note;    // technician_note
};

ViewDecisionText DecisionOf(const mapping::ViewRecord& view) {
  ViewDecisionText out;
  out.accepted = view.accepted;
  out.note = view.verdict.note;
  std::vector<std::string> rules, messages;
  for (const mapping::ViewReason& reason : view.proposal.reasons) {
    rules.push_back(RuleId(reason.rule));
    if (!reason.message.empty()) messages.push_back(reason.message);
  }
  const bool by_technician = view.verdict.decision == mapping::ViewDecision::kReject;
  if (out.accepted) {
    // The technician accepted what the proposal rejected: keep what the proposal had raised.
    if (!view.proposal.accept) out.rule = Join(rules, ",");
    return out;
  }
  if (by_technician) rules.push_back("technician");
  out.rule = Join(rules, ",");
  if (by_technician && view.proposal.accept) {
    out.reason = "rejected by the technician" + (out.note.empty() ? "" : ": " + out.note);
  } else if (!messages.empty()) {
    out.reason = Join(messages, "; ");
    if (by_technician && !out.note.empty()) out.reason += " (technician: " + out.note + ")";
  } else {
    out.reason = by_technician ? "rejected by the technician" : "rejected by the proposal";
  }
  if (out.rule.empty()) out.rule = "rejected";
  return out;
}

// The relations a record keeps: the map's own, and those of the other method beside them.
std::vector<std::pair<store::RelationMethod, const mapping::MarkerRelation*>> RelationsOf(
    const mapping::MapBuildResult& build) {
  std::vector<std::pair<store::RelationMethod, const mapping::MarkerRelation*>> out;
  const store::RelationMethod own = StoreMethod(build.map.method);
  for (const mapping::MarkerRelation& r : build.map.relations) out.emplace_back(own, &r);
  const auto& other =
      build.map.method == mapping::RelationMethod::kJoint ? build.view_mean : build.joint;
  const store::RelationMethod other_method = own == store::RelationMethod::kJoint
                                                 ? store::RelationMethod::kViewMean
                                                 : store::RelationMethod::kJoint;
  for (const mapping::MarkerRelation& r : other) out.emplace_back(other_method, &r);
  return out;
}

std::string MarkerTypeText(markers::MarkerType type) {
  return std::string(markers::MarkerTypeName(type));
}

}  // namespace

std::vector<std::string> MapSaveOptions::Validate() const {
  std::vector<std::string> problems;
  if (workstation.empty()) problems.push_back("workstation: empty (the workstation's name)");
  if (!object_model_hash.empty() && !store::IsContentHash(object_model_hash)) {
    problems.push_back("object_model_hash: '" + object_model_hash +
                       "' is not a SHA-256 of 64 lowercase hex digits");
  }
  if (!object_model_file.empty() && object_model_hash.empty()) {
    problems.push_back("object_model_file: '" + object_model_file +
                       "' given without object_model_hash (the CAD model is found by its hash)");
  }
  return problems;
}

std::vector<MarkerKey> MapMarkerKeys(const MapBuildSessionResult& result) {
  std::set<MarkerKey> keys;
  for (const auto& [method, relation] : RelationsOf(result.build)) keys.insert(relation->marker);
  if (result.build.map.reference_marker) keys.insert(*result.build.map.reference_marker);
  for (const MarkerKey& key : result.build.map.virtual_frame_markers) keys.insert(key);
  for (const mapping::ViewObservation& view : result.input.views) {
    for (const mapping::GrabObservation& grab : view.grabs) {
      for (const markers::MarkerPose3d& m : grab.markers.markers) keys.insert({m.type, m.id});
    }
  }
  return {keys.begin(), keys.end()};
}

store::MapRecord ToMapRecord(const MapBuildSessionResult& result, store::WorkstationId workstation,
                             store::CadModelId object_model,
                             const std::vector<store::MarkerId>& relation_markers,
                             const std::vector<std::vector<store::ImageHash>>& view_images) {
  const mapping::MapBuildResult& build = result.build;
  const std::vector<MarkerKey> keys = MapMarkerKeys(result);
  Require(relation_markers.size() == keys.size(),
          "ToMapRecord: relation_markers must hold one store id per MapMarkerKeys(result) entry");
  Require(result.input.views.size() == build.views.size(),
          "ToMapRecord: the result's input and build hold different numbers of views");
  std::map<MarkerKey, store::MarkerId> id_of;
  for (std::size_t i = 0; i < keys.size(); ++i) id_of[keys[i]] = relation_markers[i];

  store::MapRecord record;
  record.workstation = workstation;
  record.kind = StoreKind(build.map.kind);
  record.object_model =
      record.kind == store::MapKind::kMarkerToObject ? object_model : store::CadModelId();
  record.status = store::MapStatus::kActive;
  record.method = StoreMethod(build.map.method);
  if (build.map.reference_marker) record.reference_marker = id_of.at(*build.map.reference_marker);
  for (const MarkerKey& key : build.map.virtual_frame_markers) {
    record.virtual_frame_markers.push_back(id_of.at(key));
  }

  // Observations: per view and grab, the object (M2O) and every marker pose.
  std::map<MarkerKey, int> accepted_observations;
  for (std::size_t v = 0; v < build.views.size(); ++v) {
    const mapping::ViewRecord& view = build.views[v];
    const ViewDecisionText decision = DecisionOf(view);
    const std::vector<store::ImageHash>* images =
        v < view_images.size() ? &view_images[v] : nullptr;
    const auto& grabs = result.input.views[v].grabs;
    for (std::size_t g = 0; g < grabs.size(); ++g) {
      const mapping::GrabObservation& grab = grabs[g];
      store::MapObservationRecord base;
      base.view_index = static_cast<int>(v);
      base.grab_index = static_cast<int>(g);
      base.accepted = decision.accepted;
      base.rejection_rule = decision.rule;
      base.rejection_reason = decision.accepted ? "" : decision.reason;
      base.technician_note = decision.note;
      if (g == 0 && images != nullptr) {  // the view's kept pair is its first grab
        if (!images->empty()) base.image = (*images)[0];
        if (images->size() > 1) base.right_image = (*images)[1];
      }
      if (record.kind == store::MapKind::kMarkerToObject && grab.object) {
        store::MapObservationRecord object = base;
        object.camera_from_target =
            grab.object->camera_from_object.WithFrames(Frame::Camera(), Frame::Object());
        // An accepted view's flagged grab is left out of its mean while enough clean ones
        // remain (mapping::SummariseView): rejected with the flags' rules.
        if (decision.accepted && grab.object->flagged() &&
            !view.summary.object_from_flagged_grabs) {
          std::vector<std::string> rules;
          for (const detection::DetectionFlag& flag : grab.object->flags) {
            rules.push_back(RuleId(flag.rule));
          }
          object.accepted = false;
          object.rejection_rule = Join(rules, ",");
          object.rejection_reason =
              "left out of the view's object mean: " + grab.object->flags.front().message;
          if (grab.object->flags.front().message.empty()) {
            object.rejection_reason = "left out of the view's object mean (flagged detection)";
          }
        }
        record.observations.push_back(std::move(object));
      }
      for (const markers::MarkerPose3d& m : grab.markers.markers) {
        store::MapObservationRecord marker = base;
        marker.marker = id_of.at({m.type, m.id});
        marker.camera_from_target =
            m.camera_from_marker.WithFrames(Frame::Camera(), Frame::Marker(m.id));
        if (decision.accepted) ++accepted_observations[{m.type, m.id}];
        record.observations.push_back(std::move(marker));
      }
    }
  }

  for (const auto& [method, relation] : RelationsOf(build)) {
    store::MapMarkerRecord r;
    r.marker = id_of.at(relation->marker);
    r.method = method;
    r.marker_from_object = relation->marker_from_object;
    r.covariance = RowMajor(relation->covariance);
    r.view_count = relation->views;
    r.spread_translation_mm = MmFromM(relation->spread_translation_m);
    r.spread_rotation_deg = DegFromRad(relation->spread_rotation_rad);
    r.max_translation_mm = MmFromM(relation->max_translation_m);
    r.max_rotation_deg = DegFromRad(relation->max_rotation_rad);
    const auto count = accepted_observations.find(relation->marker);
    r.observation_count = count == accepted_observations.end() ? 0 : count->second;
    record.markers.push_back(r);
  }

  store::MapQuality& q = record.quality;
  q.view_count = static_cast<int>(build.views.size());
  q.accepted_view_count = static_cast<int>(std::count_if(build.views.begin(), build.views.end(),
                                                         [](const auto& v) { return v.accepted; }));
  double sum_t2 = 0.0, sum_r2 = 0.0;
  for (const mapping::MarkerRelation& r : build.map.relations) {
    sum_t2 += r.spread_translation_m * r.spread_translation_m;
    sum_r2 += r.spread_rotation_rad * r.spread_rotation_rad;
    q.max_spread_translation_mm =
        std::max(q.max_spread_translation_mm, MmFromM(r.spread_translation_m));
    q.max_spread_rotation_deg =
        std::max(q.max_spread_rotation_deg, DegFromRad(r.spread_rotation_rad));
  }
  if (!build.map.relations.empty()) {
    const double n = static_cast<double>(build.map.relations.size());
    q.rms_translation_mm = MmFromM(std::sqrt(sum_t2 / n));
    q.rms_rotation_deg = DegFromRad(std::sqrt(sum_r2 / n));
  }
  return record;
}

SavedMap SaveMapBuild(store::Store& store, const MapBuildSessionResult& result,
                      const MapSaveOptions& options) {
  ThrowIfProblems("map save options", options.Validate());
  if (result.status != MapBuildSessionStatus::kOk || !result.build.IsUsable()) {
    ThrowBadInput("the map session gave no map (" +
                  (result.message.empty() ? std::string(mapping::ToString(result.build.status))
                                          : result.message) +
                  "): nothing to save");
  }
  const bool m2o = result.build.map.kind == mapping::MapKind::kMarkerToObject;
  if (m2o && options.object_model_hash.empty()) {
    ThrowBadInput(
        "object_model_hash: empty, but an M2O map needs the SHA-256 of its object's CAD file");
  }
  if (!m2o && !options.object_model_hash.empty()) {
    ThrowBadInput("object_model_hash: given, but an M2M map has no object model");
  }
  if (result.input.views.size() != result.build.views.size()) {
    ThrowBadInput("the map result holds " + std::to_string(result.input.views.size()) +
                  " observed views but " + std::to_string(result.build.views.size()) +
                  " built views: it was not made by one session");
  }
  // Marker sizes from the layouts the map was built with.
  std::map<MarkerKey, double> size_m;
  for (const markers::MarkerLayout& layout : result.input.layouts) {
    size_m[{layout.type, layout.id}] = layout.size_m;
  }
  const std::vector<MarkerKey> keys = MapMarkerKeys(result);
  for (const MarkerKey& key : keys) {
    const auto it = size_m.find(key);
    if (it == size_m.end() || !(it->second > 0.0)) {
      ThrowBadInput("marker " + key.ToString() +
                    " has no layout (size) in the map result: input.layouts must hold every "
                    "marker seen");
    }
  }

  SavedMap saved;
  store.Atomically([&] {
    // Images inside the transaction: their rows roll back with a failed save (a file left
    // behind has no row and goes with the next `db gc-images`).
    std::vector<std::vector<store::ImageHash>> images(result.evidence.size());
    if (options.save_images) {
      for (std::size_t v = 0; v < result.evidence.size(); ++v) {
        const ViewEvidence& e = result.evidence[v];
        auto put = [&store](const std::filesystem::path& file, const Image8& image) {
          if (!file.empty()) return store.PutImage(ReadBytes(file));
          if (!image.pixels.empty()) return store.PutImage(EncodePng(image));
          return store::ImageHash();
        };
        const store::ImageHash left = put(e.left_file, e.images.left);
        const store::ImageHash right = put(e.right_file, e.images.right);
        if (!left.empty() || !right.empty()) images[v] = {left, right};
      }
    }
    if (const auto station = store.WorkstationByName(options.workstation)) {
      saved.workstation = station->id;
    } else {
      store::WorkstationRecord station_record;
      station_record.name = options.workstation;
      saved.workstation = store.AddWorkstation(station_record);
      saved.workstation_created = true;
    }
    store::CadModelId model;
    if (m2o) {
      if (const auto existing = store.CadModelByHash(options.object_model_hash)) {
        model = existing->id;
      } else {
        if (options.object_model_file.empty()) {
          ThrowBadInput("object_model_file: empty, but the CAD model " +
                        options.object_model_hash.substr(0, 12) +
                        "... is not in the store yet: name its file to add it");
        }
        store::CadModelRecord cad;
        cad.content_hash = options.object_model_hash;
        cad.file_name = std::filesystem::path(options.object_model_file).filename().string();
        cad.name = std::filesystem::path(options.object_model_file).stem().string();
        cad.units = store::LengthUnit::kMillimetre;
        model = store.AddCadModel(cad);
      }
    }
    std::vector<store::MarkerId> marker_ids;
    for (const MarkerKey& key : keys) {
      const std::string type = MarkerTypeText(key.type);
      const double size_mm = MmFromM(size_m.at(key));
      if (const auto existing = store.MarkerByCode(type, key.id)) {
        if (std::abs(existing->size_mm - size_mm) > 1e-6) {
          ThrowBadInput("marker " + key.ToString() + " is stored with " +
                        Fixed(existing->size_mm, 3) + " mm, but the map was built with " +
                        Fixed(size_mm, 3) +
                        " mm: check the marker size (a marker's size never changes)");
        }
        marker_ids.push_back(existing->id);
      } else {
        marker_ids.push_back(store.AddMarker({store::MarkerId(), type, key.id, size_mm}));
      }
    }
    store::MapRecord record = ToMapRecord(result, saved.workstation, model, marker_ids, images);
    record.name = options.name.empty()
                      ? std::string(store::ToString(record.kind)) + " map of " + options.workstation
                      : options.name;
    if (options.archive_previous) {
      for (const store::MapSummary& summary : store.MapsOf(saved.workstation)) {
        if (summary.kind == record.kind && summary.status == store::MapStatus::kActive) {
          store.SetMapStatus(summary.id, store::MapStatus::kArchived);
          saved.archived.push_back(summary.id);
        }
      }
    }
    saved.id = store.SaveMap(record);
  });
  return saved;
}

mapping::MarkerMap LoadMarkerMap(store::Store& store, store::MapId id) {
  const auto record = store.Map(id);
  if (!record) {
    ThrowBadInput("there is no map with id " + std::to_string(id.value()) +
                  " in the store: list the workstation's maps (`waymark-cli map show`)");
  }
  std::map<store::MarkerId, MarkerKey> keys;
  auto key_of = [&](store::MarkerId marker) {
    const auto cached = keys.find(marker);
    if (cached != keys.end()) return cached->second;
    const auto stored = store.Marker(marker);
    Require(stored.has_value(), "the store lost a marker its map refers to");
    const auto type = markers::ParseMarkerType(stored->type);
    if (!type) {
      ThrowBadInput("map " + std::to_string(id.value()) + " uses a marker of type '" +
                    stored->type + "', which this program cannot detect");
    }
    const MarkerKey key{*type, static_cast<int>(stored->code)};
    keys[marker] = key;
    return key;
  };
  mapping::MarkerMap map;
  map.kind = record->kind == store::MapKind::kMarkerToMarker ? mapping::MapKind::kMarkerToMarker
                                                             : mapping::MapKind::kMarkerToObject;
  map.method = MappingMethod(record->method);
  if (record->reference_marker.IsValid()) map.reference_marker = key_of(record->reference_marker);
  for (const store::MarkerId marker : record->virtual_frame_markers) {
    map.virtual_frame_markers.push_back(key_of(marker));
  }
  for (const store::MapMarkerRecord& m : record->markers) {
    if (m.method != record->method) continue;  // kept beside the map, not used by it
    mapping::MarkerRelation r;
    r.marker = key_of(m.marker);
    r.marker_from_object =
        m.marker_from_object.WithFrames(Frame::Marker(r.marker.id), Frame::Object());
    if (m.covariance) {
      for (int row = 0; row < 6; ++row) {
        for (int k = 0; k < 6; ++k) r.covariance(row, k) = (*m.covariance)[6 * row + k];
      }
    }
    r.views = m.view_count;
    r.spread_translation_m = MFromMm(m.spread_translation_mm);
    r.spread_rotation_rad = RadFromDeg(m.spread_rotation_deg);
    r.max_translation_m = MFromMm(m.max_translation_mm);
    r.max_rotation_rad = RadFromDeg(m.max_rotation_deg);
    map.relations.push_back(r);
  }
  std::sort(map.relations.begin(), map.relations.end(),
            [](const auto& a, const auto& b) { return a.marker < b.marker; });
  return map;
}

std::optional<store::MapId> ActiveMapOf(store::Store& store, const std::string& workstation,
                                        mapping::MapKind kind) {
  const auto station = store.WorkstationByName(workstation);
  if (!station) return std::nullopt;
  for (const store::MapSummary& summary : store.MapsOf(station->id)) {  // newest first
    if (summary.kind == StoreKind(kind) && summary.status == store::MapStatus::kActive) {
      return summary.id;
    }
  }
  return std::nullopt;
}

}  // namespace waymark::workflows

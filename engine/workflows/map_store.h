// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Saving a map session's result into the store and reading a map back for use (issue 14):
// one MapRecord with every marker relation (with its covariance and method) and every
// observation behind it (per view and grab: the object pose and each marker pose, accepted or
// rejected with the proposal's rule and the technician's note, the view's image references),
// for the workstation it belongs to. Saving a new map for a workstation archives its active map
// of the same kind in the same transaction (history kept: MapsOf lists both). Reading back gives
// the mapping::MarkerMap the servo loop and `map check` use, identical to the one saved.

#include <optional>
#include <string>
#include <vector>

#include "engine/mapping/map.h"
#include "engine/store/store.h"
#include "engine/workflows/map_build_session.h"

namespace waymark::workflows {

struct MapSaveOptions {
  std::string workstation;        // workstation name (created when new)
  std::string name;               // map name; empty: "<kind> map of <workstation>"
  std::string object_model_hash;  // M2O: SHA-256 of the CAD file (the CadModelRecord)
  std::string object_model_file;  // M2O: its file name (a new CadModelRecord)
  bool archive_previous = true;   // archive the workstation's active map of the same kind
  bool save_images = true;        // store each view's first pair (kept images or files)

  std::vector<std::string> Validate() const;
};

struct SavedMap {
  store::MapId id;
  store::WorkstationId workstation;
  bool workstation_created = false;
  std::vector<store::MapId> archived;  // maps archived by this save
};

// The markers a result refers to (relations of both methods, the M2M frame, every marker
// observed), in key order: ToMapRecord's `relation_markers` are their store ids in this order.
std::vector<mapping::MarkerKey> MapMarkerKeys(const MapBuildSessionResult& result);

// The record of a built result (images by hash, empty where none was given): the map's
// relations (result.build.map.method) and those of the other method beside them, each with its
// covariance; one observation per view, grab and target (the object for M2O, every marker
// pose), accepted or rejected with the rule ids and the technician's note. view_images[v] is
// {left, right} of view v's first pair (empty: none); they go with the view's grab 0.
store::MapRecord ToMapRecord(const MapBuildSessionResult& result, store::WorkstationId workstation,
                             store::CadModelId object_model,
                             const std::vector<store::MarkerId>& relation_markers,
                             const std::vector<std::vector<store::ImageHash>>& view_images);

// Saves a built result (status kOk). Throws BadInput for bad options or a result without a map
// (nothing saved); EnvironmentError when an image cannot be read or the store fails. Workstation,
// CAD model, markers, the record and the archiving are one transaction.
SavedMap SaveMapBuild(store::Store& store, const MapBuildSessionResult& result,
                      const MapSaveOptions& options);

// The map as the mapping module uses it. Throws BadInput when there is no map with this id.
mapping::MarkerMap LoadMarkerMap(store::Store& store, store::MapId id);
// The workstation's active map of `kind` (nullopt when none).
std::optional<store::MapId> ActiveMapOf(store::Store& store, const std::string& workstation,
                                        mapping::MapKind kind);

}  // namespace waymark::workflows

// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Maps as self-contained JSON documents, for `waymark-cli db export-map` / `import-map` and for
// moving a map between installations. The document names markers by (type, code), the
// workstation by name and the CAD model by content hash, so it does not depend on the ids of
// the store it came from. Layout: docs/store.md, "Map exchange format".

#include <string>
#include <string_view>

#include "engine/store/store.h"

namespace waymark::store {

// Throws std::invalid_argument when there is no map with this id.
std::string ExportMapJson(Store& store, MapId id);

struct MapImportResult {
  MapId map;
  bool created_workstation = false;
  bool created_object_model = false;
  int created_markers = 0;
  // Image references whose image is not in this store; they are imported as "no image".
  int dropped_image_references = 0;
};

// Adds the map (and any workstation, CAD model and markers it needs that the store lacks) in
// one transaction. Throws std::invalid_argument naming `source_name` and the field
// ("map.json: observations[3].camera_from_target.matrix: ...") when the document is invalid,
// and when a marker it names exists with a different size.
MapImportResult ImportMapJson(Store& store, std::string_view json, std::string_view source_name);

}  // namespace waymark::store

// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Scene: the workstation built from a scenario, as the renderer sees it: textured planes
// (table, plates, markers with their manufacturing errors applied), CAD parts (the real-part mesh
// the renderer draws and the CAD mesh algorithms get), lights. World frame = workstation frame,
// metres.

#include <memory>
#include <string>
#include <vector>

#include "engine/cad/mesh.h"
#include "engine/geometry/pose.h"
#include "engine/pattern/planar_pattern.h"
#include "engine/sim/scenario.h"

namespace waymark::sim {

struct ScenePlane {
  std::string name;
  Pose world_from_plane;
  pattern::PlanarPattern pattern;  // as built (true geometry), acceleration grid prepared
};

struct ScenePart {
  std::string name;
  Pose world_from_object;
  std::shared_ptr<const cad::Mesh> real_mesh;  // drawn
  std::shared_ptr<const cad::Mesh> cad_mesh;   // the model algorithms are given
  double reflectance = 0.5;
};

struct Scene {
  std::vector<ScenePlane> planes;
  std::vector<ScenePart> parts;
  std::vector<LightOptions> lights;
  double ambient = 0.3;

  const ScenePlane* FindPlane(const std::string& name) const;
  const ScenePart* FindPart(const std::string& name) const;
};

// Builds the scene; pattern tolerances are drawn from the scenario seed. Model files are
// resolved against scenario.base_directory; "builtin:demo_cad" / "builtin:demo_real" give the
// generated demo part. Throws EnvironmentError when a model file cannot be read.
Scene BuildScene(const Scenario& scenario);

// Loads a part model by scenario name (file or builtin).
std::shared_ptr<const cad::Mesh> LoadPartModel(const Scenario& scenario, const std::string& model,
                                               double metres_per_unit);

}  // namespace waymark::sim

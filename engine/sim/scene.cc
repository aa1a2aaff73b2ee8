// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/sim/scene.h"

#include "engine/core/errors.h"
#include "engine/core/random.h"
#include "engine/core/validation.h"
#include "engine/pattern/baseline_markers.h"
#include "engine/pattern/fpm_pattern.h"
#include "engine/pattern/qrcm_marker.h"

namespace waymark::sim {

const ScenePlane* Scene::FindPlane(const std::string& name) const {
  for (const auto& p : planes) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

const ScenePart* Scene::FindPart(const std::string& name) const {
  for (const auto& p : parts) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

std::shared_ptr<const cad::Mesh> LoadPartModel(const Scenario& scenario, const std::string& model,
                                               double metres_per_unit) {
  if (model == "builtin:demo_cad")
    return std::make_shared<cad::Mesh>(cad::MakeDemoPart(cad::DemoCadPartOptions()));
  if (model == "builtin:demo_real") {
    return std::make_shared<cad::Mesh>(cad::MakeDemoPart(cad::DemoRealPartOptions()));
  }
  return std::make_shared<cad::Mesh>(cad::LoadMesh(scenario.ResolvePath(model), metres_per_unit));
}

Scene BuildScene(const Scenario& s) {
  ThrowIfProblems("scenario", ValidateScenario(s));
  Scene scene;
  scene.lights = s.lights;
  scene.ambient = s.ambient;
  scene.planes.push_back(
      {"table", Pose(),
       pattern::MakeUniformPlane("table", s.workstation.table_size_x_mm,
                                 s.workstation.table_size_y_mm, s.workstation.table_reflectance)});
  for (const auto& p : s.workstation.patterns) {
    const std::uint64_t seed = MixSeed(s.seed, HashName("pattern:" + p.name));
    pattern::PlanarPattern built;
    switch (p.kind) {
      case PatternKind::kCalibrationPlate:
        built = pattern::MakeCalibrationPlate(p.plate, seed, p.name);
        break;
      case PatternKind::kSquareMarker:
        built =
            pattern::MakeSquareMarker(p.marker_id, p.marker_size_mm, p.marker_tolerance_mm, seed);
        break;
      case PatternKind::kTestPattern:
        built = pattern::MakeTestPattern(p.test_size_mm);
        break;
      case PatternKind::kChessboard:
        built = pattern::MakeChessboard(p.chessboard, seed, p.name);
        break;
      case PatternKind::kCharuco:
        built = pattern::MakeCharucoBoard(p.charuco, seed, p.name);
        break;
      case PatternKind::kUniform:
        built = pattern::MakeUniformPlane(p.name, p.size_x_mm, p.size_y_mm, p.reflectance);
        break;
      case PatternKind::kFpm:
        built = pattern::MakeFpmMarker(p.marker_id, p.marker_size_mm, p.marker_tolerance_mm, seed);
        break;
      case PatternKind::kAprilTag:
        // ValidateScenario checked the family (tag36h11 is the only one) and the id.
        built = pattern::MakeAprilTagPattern(p.marker_id, p.marker_size_mm, p.marker_tolerance_mm,
                                             seed);
        break;
      case PatternKind::kAruco:
        built = pattern::MakeArucoPattern(*pattern::ParseArucoDictionary(p.dictionary), p.marker_id,
                                          p.marker_size_mm, p.marker_tolerance_mm, seed);
        break;
      case PatternKind::kQrcm: {
        pattern::QrcmMarkerOptions o;
        o.size_mm = p.marker_size_mm;
        o.tolerance_mm = p.marker_tolerance_mm;
        built = pattern::MakeQrcmMarker(p.marker_id, o, seed);
        break;
      }
    }
    scene.planes.push_back({p.name, p.world_from_plane, std::move(built)});
  }
  for (const auto& part : s.workstation.parts) {
    scene.parts.push_back(
        {part.name, part.world_from_object, LoadPartModel(s, part.real_model, part.metres_per_unit),
         LoadPartModel(s, part.cad_model, part.metres_per_unit), part.reflectance});
  }
  return scene;
}

}  // namespace waymark::sim

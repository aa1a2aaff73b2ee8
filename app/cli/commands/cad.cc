// SPDX-License-Identifier: GPL-3.0-or-later
// `waymark-cli cad`: CAD models as object detection will use them (engine/cad/cad_model.h).
//   cad info FILE [--unit mm|m|inch|um] [--chordal-mm T] [--angular-deg A] [--json]
// imports the file (STEP, STL, OBJ, PLY), checks it and prints its extent, triangles, the
// fingerprint that keys shape-model caches, the circular holes and the SBM-ECT feature hole.

#include <cmath>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "app/cli/args.h"
#include "app/cli/command.h"
#include "engine/cad/cad_model.h"
#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/units.h"

namespace waymark::cli {
namespace {

constexpr const char* kUsage =
    "Usage:\n"
    "  waymark-cli cad info FILE [--unit mm|m|inch|um] [--chordal-mm T] [--angular-deg A]\n"
    "                            [--json]\n"
    "      Imports a CAD file (.step/.stp through Open CASCADE, .stl/.obj/.ply through assimp),\n"
    "      checks it (closed, manifold, no degenerate triangles, at most 2 million triangles,\n"
    "      2 mm to 2 m large) and prints its extent (mm), triangles, fingerprint, the circular\n"
    "      holes (centre mm, axis, diameter mm, largest rim first) and the feature hole SBM-ECT\n"
    "      uses (the largest rim on a flat face). Bad or implausible files: exit 2.\n"
    "      --unit         the unit of an STL/OBJ/PLY file (default mm); STEP files state theirs\n"
    "      --chordal-mm   STEP tessellation: max distance mesh to surface (default 0.01 mm)\n"
    "      --angular-deg  STEP tessellation: max angle between facet normals (default 5)\n"
    "      --json         the same as JSON on stdout";

double NumberArg(const ParsedArgs& args, const std::string& name, double fallback) {
  const auto text = args.Value(name);
  if (!text) return fallback;
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(*text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text->size() || !std::isfinite(v)) {
    ThrowBadInput("--" + name + ": expected a number, got '" + *text + "'");
  }
  return v;
}

double UnitArg(const std::string& text) {
  if (text == "mm") return 0.001;
  if (text == "m") return 1.0;
  if (text == "inch") return 0.0254;
  if (text == "um") return 1e-6;
  ThrowBadInput("--unit: expected mm, m, inch or um, got '" + text + "'");
}

// Fixed without the sign of a value that rounds to zero ("-0.000" -> "0.000").
std::string Number(double value, int digits) {
  std::string text = Fixed(value, digits);
  if (text.front() == '-' && text.find_first_not_of("-0.") == std::string::npos) text.erase(0, 1);
  return text;
}

std::string Vec(const Eigen::Vector3d& v, double scale, int digits) {
  return "(" + Number(scale * v.x(), digits) + ", " + Number(scale * v.y(), digits) + ", " +
         Number(scale * v.z(), digits) + ")";
}

nlohmann::json VecJson(const Eigen::Vector3d& v, double scale) {
  return {scale * v.x(), scale * v.y(), scale * v.z()};
}

nlohmann::json HoleJson(const cad::HoleFeature& h) {
  return {{"centre_mm", VecJson(h.centre_m, kMmPerM)},
          {"axis", VecJson(h.axis, 1.0)},
          {"diameter_mm", 2.0 * MmFromM(h.radius_m)},
          {"depth_mm", MmFromM(h.depth_m)},
          {"fit_rms_mm", MmFromM(h.fit_rms_m)}};
}

int RunInfo(const ParsedArgs& args, CommandContext& context) {
  if (args.positionals().size() != 2) {
    ThrowBadInput("expected `cad info FILE`, got " + std::to_string(args.positionals().size() - 1) +
                  " argument(s) after 'info'");
  }
  cad::CadImportOptions options;
  if (const auto unit = args.Value("unit")) options.metres_per_unit = UnitArg(*unit);
  options.chordal_tolerance_mm = NumberArg(args, "chordal-mm", options.chordal_tolerance_mm);
  options.angular_tolerance_deg = NumberArg(args, "angular-deg", options.angular_tolerance_deg);
  const cad::CadModel model = cad::ImportCadModel(args.positionals()[1], options);
  const cad::Mesh& mesh = model.mesh;
  const Eigen::Vector3d extent = mesh.BoundsMax() - mesh.BoundsMin();
  if (args.Has("json")) {
    nlohmann::json out = {{"file", model.source_path},
                          {"name", model.name},
                          {"format", model.format},
                          {"metres_per_unit", model.metres_per_unit},
                          {"extent_mm", VecJson(extent, kMmPerM)},
                          {"bounds_min_mm", VecJson(mesh.BoundsMin(), kMmPerM)},
                          {"bounds_max_mm", VecJson(mesh.BoundsMax(), kMmPerM)},
                          {"triangles", mesh.triangles().size()},
                          {"vertices", mesh.vertices().size()},
                          {"fingerprint", model.fingerprint},
                          {"holes", nlohmann::json::array()},
                          {"feature_hole", model.feature_hole}};
    if (model.format == "step") {
      out["chordal_tolerance_mm"] = options.chordal_tolerance_mm;
      out["angular_tolerance_deg"] = options.angular_tolerance_deg;
    }
    for (const auto& h : model.holes) out["holes"].push_back(HoleJson(h));
    context.out << out.dump(2) << "\n";
    return kExitOk;
  }
  std::ostream& o = context.out;
  o << "CAD model " << model.name << " (" << model.format << ", " << model.source_path << ")\n";
  o << "  unit: " << Fixed(model.metres_per_unit * 1e3, 6) << " mm per file unit"
    << (model.format == "step" ? " (stated by the STEP file)" : "") << "\n";
  if (model.format == "step") {
    o << "  tessellation: chordal " << Fixed(options.chordal_tolerance_mm, 4) << " mm, angular "
      << Fixed(options.angular_tolerance_deg, 2) << " deg\n";
  }
  o << "  extent: " << Fixed(MmFromM(extent.x()), 3) << " x " << Fixed(MmFromM(extent.y()), 3)
    << " x " << Fixed(MmFromM(extent.z()), 3) << " mm, from " << Vec(mesh.BoundsMin(), kMmPerM, 3)
    << " to " << Vec(mesh.BoundsMax(), kMmPerM, 3) << " mm\n";
  o << "  triangles: " << mesh.triangles().size() << " (" << mesh.vertices().size()
    << " vertices)\n";
  o << "  fingerprint: " << model.fingerprint << "\n";
  o << "  holes: " << model.holes.size() << (model.holes.empty() ? "" : ", largest rim first")
    << "\n";
  for (std::size_t i = 0; i < model.holes.size(); ++i) {
    const cad::HoleFeature& h = model.holes[i];
    o << "    #" << i << "  centre " << Vec(h.centre_m, kMmPerM, 3) << " mm  axis "
      << Vec(h.axis, 1.0, 4) << "  Ø " << Fixed(2.0 * MmFromM(h.radius_m), 3) << " mm  depth "
      << Fixed(MmFromM(h.depth_m), 3) << " mm\n";
  }
  if (model.feature_hole >= 0) {
    const cad::HoleFeature& h = model.holes[static_cast<std::size_t>(model.feature_hole)];
    o << "  feature hole: #" << model.feature_hole << ", Ø " << Fixed(2.0 * MmFromM(h.radius_m), 3)
      << " mm at " << Vec(h.centre_m, kMmPerM, 3) << " mm, axis " << Vec(h.axis, 1.0, 4)
      << " (the largest rim on a flat face)\n";
  } else {
    o << "  feature hole: none (no circular hole found; SBM-ECT needs one)\n";
  }
  return kExitOk;
}

int RunCad(const std::vector<std::string>& raw, CommandContext& context) {
  const ParsedArgs args(raw, OptionSpec{{"unit", "chordal-mm", "angular-deg"}, {"json"}});
  if (args.positionals().empty()) ThrowBadInput("cad needs an action: info");
  const std::string& action = args.positionals()[0];
  if (action == "info") return RunInfo(args, context);
  ThrowBadInput("cad: unknown action '" + action + "' (expected info)");
}

[[maybe_unused]] const bool kRegistered =
    RegisterCommand({"cad", "import and check CAD models (STEP, STL, OBJ, PLY)", kUsage, RunCad});

}  // namespace
}  // namespace waymark::cli

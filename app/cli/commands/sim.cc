// SPDX-License-Identifier: GPL-3.0-or-later
// `waymark-cli sim ...`: the simulator, headless.
//   sim render --scenario S.json --out DIR [--robot-pose x,y,z,rx,ry,rz | --view x,y,z,a,b,g]
//              [--width W --height H] [--seed N]
//     writes left.png, right.png (8-bit raw images), ground_truth.json and scenario.json (the
//     scenario used, every field resolved) into DIR.
//   sim schema            prints the scenario field table (docs/scenario.md embeds it)
//   sim demo-part --out DIR   writes the generated demo part (CAD and real part) as OBJ files
//   sim capture ...       renders a capture directory (sim_capture.cc)

#include <chrono>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <sstream>

#include "app/cli/args.h"
#include "app/cli/command.h"
#include "app/cli/commands/sim_capture.h"
#include "engine/cad/mesh.h"
#include "engine/camera/image_io.h"
#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/sim/ground_truth.h"
#include "engine/sim/scenario.h"
#include "engine/sim/simulated_camera_pair.h"

namespace waymark::cli {

void ApplyResolutionAndSeed(const ParsedArgs& args, int min_side_px, sim::Scenario& scenario) {
  if (args.Has("width") != args.Has("height")) {
    ThrowBadInput("--width and --height must be given together");
  }
  if (args.Has("width")) {
    const long long w = *args.Integer("width");
    const long long h = *args.Integer("height");
    if (w < min_side_px || h < min_side_px || w > 20000 || h > 20000) {
      ThrowBadInput("--width/--height must be in [" + std::to_string(min_side_px) +
                    ", 20000], got " + std::to_string(w) + " x " + std::to_string(h));
    }
    sim::SetResolution(scenario, static_cast<int>(w), static_cast<int>(h));
  }
  if (args.Has("seed")) {
    const long long seed = *args.Integer("seed");
    if (seed < 0) ThrowBadInput("--seed must be >= 0, got " + std::to_string(seed));
    scenario.seed = static_cast<std::uint64_t>(seed);
  }
}

namespace {

std::vector<double> ParseNumbers(const std::string& option, const std::string& text,
                                 std::size_t count) {
  std::vector<double> values;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    try {
      std::size_t used = 0;
      values.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      ThrowBadInput("--" + option + ": '" + item + "' is not a number");
    }
  }
  if (values.size() != count) {
    ThrowBadInput("--" + option + " expects " + std::to_string(count) +
                  " comma-separated numbers, got " + std::to_string(values.size()));
  }
  return values;
}

void WriteFile(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out) {
    throw EnvironmentError(EnvironmentKind::kFileSystem, "cannot write '" + path.string() + "'");
  }
}

int RunRender(const std::vector<std::string>& raw, CommandContext& context) {
  const ParsedArgs args(
      raw, OptionSpec{{"scenario", "out", "robot-pose", "view", "width", "height", "seed"}, {}});
  if (args.positionals().size() != 1) ThrowBadInput("sim render takes no extra arguments");
  sim::Scenario scenario = sim::LoadScenario(args.Required("scenario"));
  const std::filesystem::path out = args.Required("out");
  ApplyResolutionAndSeed(args, 16, scenario);
  if (args.Has("robot-pose") && args.Has("view")) {
    ThrowBadInput("give either --robot-pose or --view, not both");
  }
  Pose world_from_left = scenario.world_from_camera_view;
  if (const auto pose = args.Value("robot-pose")) {
    // UR-style TCP pose of the flange in the base frame: metres and rotation vector (radians).
    // The robot is taken as perfect here (the simulated robot with its errors is separate).
    const auto v = ParseNumbers("robot-pose", *pose, 6);
    const Pose base_from_flange =
        Pose::FromTranslationRotationVector({v[0], v[1], v[2]}, {v[3], v[4], v[5]});
    world_from_left = scenario.world_from_base * base_from_flange * scenario.rig.flange_from_camera;
  } else if (const auto view = args.Value("view")) {
    const auto v = ParseNumbers("view", *view, 6);
    Vector6d p;
    p << v[0], v[1], v[2], v[3], v[4], v[5];
    world_from_left = Pose::FromXyzMmEulerDeg(p);
  }
  scenario.world_from_camera_view = world_from_left;
  // The scenario written next to the images must render on its own: model paths absolute.
  for (auto& part : scenario.workstation.parts) {
    for (std::string* model : {&part.cad_model, &part.real_model}) {
      if (model->rfind("builtin:", 0) != 0) {
        *model = std::filesystem::absolute(scenario.ResolvePath(*model)).string();
      }
    }
  }
  std::error_code error;
  std::filesystem::create_directories(out, error);
  if (error) {
    throw EnvironmentError(EnvironmentKind::kFileSystem,
                           "cannot create '" + out.string() + "': " + error.message());
  }
  const auto start = std::chrono::steady_clock::now();
  sim::SimulatedCameraPair pair(scenario);
  pair.Open();
  const FramePair frames = pair.Grab();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  SaveGreyImage(out / "left.png", frames.left);
  SaveGreyImage(out / "right.png", frames.right);
  WriteFile(out / "ground_truth.json", sim::GroundTruthToJson(pair.Truth()));
  WriteFile(out / "scenario.json", sim::ScenarioToJson(scenario));
  context.out << "rendered " << frames.left.width << " x " << frames.left.height
              << " stereo pair in " << seconds << " s\n"
              << "  " << (out / "left.png").string() << "\n  " << (out / "right.png").string()
              << "\n  " << (out / "ground_truth.json").string() << "\n  "
              << (out / "scenario.json").string() << "\n";
  return kExitOk;
}

int RunDemoPart(const std::vector<std::string>& raw, CommandContext& context) {
  const ParsedArgs args(raw, OptionSpec{{"out"}, {}});
  if (args.positionals().size() != 1) {
    ThrowBadInput("sim demo-part takes no extra arguments");
  }
  const std::filesystem::path out = args.Required("out");
  std::filesystem::create_directories(out);
  const auto cad = cad::MakeDemoPart(cad::DemoCadPartOptions());
  const auto real = cad::MakeDemoPart(cad::DemoRealPartOptions());
  WriteFile(out / "demo_part_cad.obj", cad::ToObj(cad, cad::kDemoCadComment));
  WriteFile(out / "demo_part_real.obj", cad::ToObj(real, cad::kDemoRealComment));
  context.out << "wrote " << (out / "demo_part_cad.obj").string() << " (" << cad.triangles().size()
              << " triangles) and " << (out / "demo_part_real.obj").string() << " ("
              << real.triangles().size() << " triangles)\n";
  return kExitOk;
}

int RunSim(const std::vector<std::string>& args, CommandContext& context) {
  if (args.empty()) {
    ThrowBadInput("sim needs a subcommand: render, capture, schema or demo-part");
  }
  if (args[0] == "render") return RunRender(args, context);
  if (args[0] == "demo-part") return RunDemoPart(args, context);
  if (args[0] == "capture") return RunSimCapture(args, context);
  if (args[0] == "schema") {
    if (args.size() != 1) ThrowBadInput("sim schema takes no arguments");
    context.out << sim::ScenarioSchemaMarkdown();
    return kExitOk;
  }
  ThrowBadInput("unknown sim subcommand '" + args[0] +
                "' (expected render, capture, schema or demo-part)");
}

[[maybe_unused]] const bool kRegistered = RegisterCommand(
    {"sim", "render simulated stereo images with ground truth",
     "Usage:\n"
     "  waymark-cli sim render --scenario S.json --out DIR [--robot-pose x,y,z,rx,ry,rz]\n"
     "                         [--view x,y,z,a,b,g] [--width W --height H] [--seed N]\n"
     "      Writes left.png, right.png, ground_truth.json and scenario.json into DIR.\n"
     "      --robot-pose  flange pose in the base frame, UR style (m, rotation vector rad);\n"
     "                    the camera follows through the scenario's hand-eye (perfect robot)\n"
     "      --view        left camera pose in the world, mm and thesis Euler angles (deg)\n"
     "      --width/--height  smaller images of the same view (pixel size scaled)\n"
     "  waymark-cli sim capture ... (see below)\n"
     "  waymark-cli sim schema\n"
     "      Prints the scenario file's field table (see docs/scenario.md).\n"
     "  waymark-cli sim demo-part --out DIR\n"
     "      Writes the generated demo part (demo_part_cad.obj, demo_part_real.obj).\n"
     "sim capture:\n" +
         std::string(kSimCaptureUsage),
     RunSim});

}  // namespace
}  // namespace waymark::cli

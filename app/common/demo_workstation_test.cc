// SPDX-License-Identifier: GPL-3.0-or-later
#include "app/common/demo_workstation.h"

#include <gtest/gtest.h>

#include <fstream>

#include "app/common/demo_devices.h"
#include "app/common/resources.h"
#include "engine/core/errors.h"

namespace waymark::app {
namespace {

// A scratch folder with a copy of the demo scenario (and its part files), so test workstation
// files can name it.
std::filesystem::path ScratchDir() {
  const auto dir = std::filesystem::temp_directory_path() / "waymark_demo_workstation_test";
  std::filesystem::create_directories(dir);
  for (const char* name : {"scenario.json", "demo_part_cad.obj", "demo_part_real.obj"}) {
    std::filesystem::copy_file(ResourceDirectory() / "demo" / name, dir / name,
                               std::filesystem::copy_options::overwrite_existing);
  }
  return dir;
}

std::filesystem::path WriteTemp(const std::string& name, const std::string& text) {
  const auto path = ScratchDir() / name;
  std::ofstream(path) << text;
  return path;
}

std::string ErrorOf(const std::filesystem::path& path) {
  try {
    (void)LoadDemoWorkstation(path);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  ADD_FAILURE() << path << " was accepted";
  return {};
}

TEST(DemoWorkstation, ShippedFileDescribesTheFpmLayoutOfTheScenario) {
  const DemoWorkstation ws = LoadDemoWorkstation(ResourceDirectory() / "demo" / "workstation.json");
  EXPECT_FALSE(ws.name.empty());
  ASSERT_EQ(ws.markers.size(), 4u);  // the thesis layout: four 3D markers around the part
  for (std::size_t i = 0; i < ws.markers.size(); ++i) {
    EXPECT_EQ(ws.markers[i].type, "fpm");
    EXPECT_EQ(ws.markers[i].id, static_cast<int>(5 + i));
    EXPECT_EQ(ws.markers[i].size_mm, 60.0);
    EXPECT_NEAR(MarkerYawDeg(ws.markers[i]), 15.0 * static_cast<double>(i), 1e-9);
  }
  EXPECT_NEAR(ws.markers[1].world_from_marker.translation().x(), 0.120, 1e-12);
  EXPECT_NEAR(ws.markers[1].world_from_marker.translation().y(), -0.090, 1e-12);
  // The part's size comes from its CAD mesh (100 x 60 x 20 mm, the thesis part).
  EXPECT_NEAR(ws.part_size_mm[0], 100.0, 1e-6);
  EXPECT_NEAR(ws.part_size_mm[1], 60.0, 1e-6);
  EXPECT_NEAR(ws.part_size_mm[2], 20.0, 1e-6);
  ASSERT_NE(ws.part_cad_mesh, nullptr);
  EXPECT_NEAR(ws.world_from_part.translation().z(), 0.020, 1e-12);  // top face 20 mm up
  EXPECT_NE(ws.calibration_plate.find("7 x 7 circle-mark plate, 112.5 mm"), std::string::npos)
      << ws.calibration_plate;
  EXPECT_EQ(ws.scenario_file.filename(), "scenario.json");
  const std::string summary = Summarize(ws);
  EXPECT_NE(summary.find(ws.part_name), std::string::npos);
  EXPECT_NE(summary.find("Markers (4)"), std::string::npos) << summary;
  EXPECT_NE(summary.find("fpm #7, 60 mm, at (120, 90) mm, turned 30 deg"), std::string::npos)
      << summary;
}

TEST(DemoWorkstation, MissingFieldIsNamed) {
  EXPECT_NE(ErrorOf(WriteTemp("missing.json", R"({"name": "x"})")).find("'description'"),
            std::string::npos);
}

TEST(DemoWorkstation, LayoutFieldsOfTheOldFormatPointToTheScenario) {
  const std::string error = ErrorOf(WriteTemp("old.json", R"({"name": "x", "description": "d",
      "part": {"name": "p", "scenario_part": "demo_part"}, "scenario": "scenario.json",
      "markers": []})"));
  EXPECT_NE(error.find("unknown field 'markers'"), std::string::npos) << error;
  EXPECT_NE(error.find("read from the scenario"), std::string::npos) << error;
}

TEST(DemoWorkstation, PartNotInTheScenarioIsNamedWithTheScenarioParts) {
  const std::string error = ErrorOf(WriteTemp("part.json", R"({"name": "x", "description": "d",
      "part": {"name": "p", "scenario_part": "gearbox"}, "scenario": "scenario.json"})"));
  EXPECT_NE(error.find("part.scenario_part: no part named 'gearbox'"), std::string::npos) << error;
  EXPECT_NE(error.find("'demo_part'"), std::string::npos) << error;
}

TEST(DemoWorkstation, BadFilesAreRejected) {
  EXPECT_THROW(LoadDemoWorkstation(WriteTemp("broken.json", "{ not json")), std::invalid_argument);
  EXPECT_THROW(LoadDemoWorkstation(WriteTemp("empty_name.json", R"({"name": "", "description":
      "d", "part": {"name": "p", "scenario_part": "demo_part"}, "scenario": "scenario.json"})")),
               std::invalid_argument);
  EXPECT_THROW(LoadDemoWorkstation("/nonexistent/waymark.json"), EnvironmentError);
  EXPECT_THROW(LoadDemoWorkstation(WriteTemp("no_scenario.json", R"({"name": "x",
      "description": "d", "part": {"name": "p", "scenario_part": "demo_part"},
      "scenario": "missing_scenario.json"})")),
               EnvironmentError);
}

TEST(DemoDevices, CameraPairRendersTheScenarioAtTheRequestedSize) {
  const DemoWorkstation ws = LoadDemoWorkstation(ResourceDirectory() / "demo" / "workstation.json");
  DemoCameraOptions options;
  options.width_px = 320;
  options.height_px = 256;
  const auto pair = MakeDemoCameraPair(ws, options);
  ASSERT_NE(pair, nullptr);
  EXPECT_EQ(pair->Width(), 320);
  EXPECT_EQ(pair->Height(), 256);
}

TEST(DemoDevices, BadOptionsAreRejectedWithEveryProblem) {
  DemoCameraOptions options;
  options.render_threads = -1;
  options.width_px = 320;
  const auto problems = options.Validate();
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_NE(problems[0].find("render_threads"), std::string::npos);
  EXPECT_NE(problems[1].find("give both or neither"), std::string::npos);
  const DemoWorkstation ws = LoadDemoWorkstation(ResourceDirectory() / "demo" / "workstation.json");
  EXPECT_THROW(MakeDemoCameraPair(ws, options), std::invalid_argument);
}

}  // namespace
}  // namespace waymark::app

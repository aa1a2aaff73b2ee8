// SPDX-License-Identifier: GPL-3.0-or-later
#include "app/common/demo_workstation.h"

#include <gtest/gtest.h>

#include <fstream>

#include "app/common/resources.h"
#include "engine/core/errors.h"

namespace waymark::app {
namespace {

std::filesystem::path WriteTemp(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / name;
  std::ofstream(path) << text;
  return path;
}

TEST(DemoWorkstation, ShippedFileLoads) {
  const DemoWorkstation ws =
      LoadDemoWorkstation(ResourceDirectory() / "demo" / "workstation.json");
  EXPECT_FALSE(ws.name.empty());
  EXPECT_EQ(ws.markers.size(), 4u);  // the thesis layout: four 3D markers around the part
  const std::string summary = Summarize(ws);
  EXPECT_NE(summary.find(ws.part_name), std::string::npos);
}

TEST(DemoWorkstation, MissingFieldIsNamed) {
  const auto path = WriteTemp("waymark_demo_missing.json", R"({"name": "x"})");
  try {
    LoadDemoWorkstation(path);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'description'"), std::string::npos) << e.what();
  }
}

TEST(DemoWorkstation, BadValuesAreRejected) {
  const auto path = WriteTemp("waymark_demo_bad.json", R"({"name": "x", "description": "d",
      "part": {"name": "p", "size_mm": [100, -1, 20]}, "calibration_plate": "c", "markers": []})");
  EXPECT_THROW(LoadDemoWorkstation(path), std::invalid_argument);
  const auto broken = WriteTemp("waymark_demo_broken.json", "{ not json");
  EXPECT_THROW(LoadDemoWorkstation(broken), std::invalid_argument);
  EXPECT_THROW(LoadDemoWorkstation("/nonexistent/waymark.json"), EnvironmentError);
}

}  // namespace
}  // namespace waymark::app

// SPDX-License-Identifier: GPL-3.0-or-later
// Scenario pattern kind "fpm": the 3D Fiducial Propeller marker of engine/pattern/fpm_pattern.h.
#include <gtest/gtest.h>

#include "engine/pattern/fpm_pattern.h"
#include "engine/sim/scenario.h"
#include "engine/sim/scene.h"

namespace waymark::sim {
namespace {

TEST(FpmScenarioTest, FpmKindBuildsTheMarkerWithItsPrintTolerance) {
  const Scenario s = ParseScenario(
      R"({"workstation": {"patterns": [{"name": "m7", "kind": "fpm", "marker_id": 7,
          "marker_size_mm": 50, "marker_tolerance_mm": 0.1}]}})",
      "fpm.json", {});
  ASSERT_EQ(s.workstation.patterns.size(), 1u);
  EXPECT_EQ(s.workstation.patterns[0].kind, PatternKind::kFpm);
  const Scene scene = BuildScene(s);
  const ScenePlane* plane = scene.FindPlane("m7");
  ASSERT_NE(plane, nullptr);
  EXPECT_EQ(plane->pattern.name(), "fpm_7");
  const auto centre = plane->pattern.FindFeaturePoint("sub_id");
  ASSERT_TRUE(centre.has_value());
  EXPECT_LE((centre->truth - centre->nominal).norm(), 0.5e-4 + 1e-12);
  const auto corner = plane->pattern.FindFeaturePoint("sub_3");
  ASSERT_TRUE(corner.has_value());
  EXPECT_NEAR(corner->nominal.x(), 0.015, 1e-12);  // 0.3 x 50 mm
  // The JSON round trip keeps the kind.
  EXPECT_NE(ScenarioToJson(s).find("\"fpm\""), std::string::npos);
}

TEST(FpmScenarioTest, IdOutsideTheCodeTableNamesTheField) {
  for (const int id : {4, pattern::FpmMaxMarkerId() + 1}) {
    const std::string json = R"({"workstation": {"patterns": [{"name": "m", "kind": "fpm",
        "marker_id": )" + std::to_string(id) +
                             "}]}}";
    try {
      (void)ParseScenario(json, "bad.json", {});
      ADD_FAILURE() << "id " << id << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("workstation.patterns[0].marker_id"), std::string::npos)
          << e.what();
    }
  }
}

}  // namespace
}  // namespace waymark::sim

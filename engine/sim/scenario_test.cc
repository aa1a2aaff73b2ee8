// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/sim/scenario.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/units.h"

namespace waymark::sim {
namespace {

std::string ParseError(const std::string& json) {
  try {
    (void)ParseScenario(json, "test.json", {});
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(ScenarioTest, DefaultsReproduceTheThesisSetup) {
  const Scenario s = DefaultScenario();
  const CameraModel left = s.rig.left.Model();
  EXPECT_EQ(left.width(), 2560);
  EXPECT_EQ(left.height(), 2048);
  EXPECT_DOUBLE_EQ(left.intrinsics().fx, 2500.0);  // 12.5 mm / 5 µm
  EXPECT_NEAR(MmFromM(s.rig.left.DepthOfFieldNearM()), 417.28, 0.01);
  EXPECT_NEAR(MmFromM(s.rig.left.DepthOfFieldFarM()), 488.28, 0.01);
  // Table 9: baseline ~113.7 mm (the right camera in the left frame), ~13.7° convergence.
  const Pose& left_from_right = s.rig.left_from_right;
  EXPECT_NEAR(MmFromM(left_from_right.translation().norm()), 114.5, 0.1);
  EXPECT_NEAR(MmFromM(left_from_right.translation().x()), 113.68, 1e-9);
  const Eigen::Vector3d right_axis = left_from_right.rotation().col(2);
  EXPECT_NEAR(DegFromRad(std::acos(right_axis.z())), 13.7, 0.05);
  EXPECT_LT(right_axis.x(), 0.0);  // converging towards the left camera's axis
  // Table 34 is camera_from_flange.
  const Vector6d table34 = s.rig.flange_from_camera.inverse().ToXyzMmEulerDeg();
  EXPECT_NEAR(table34[0], 68.69, 1e-9);
  EXPECT_NEAR(table34[1], 124.6, 1e-9);
  EXPECT_NEAR(table34[2], -57.47, 1e-9);
  EXPECT_NEAR(table34[3], 11.26, 1e-9);
  EXPECT_NEAR(table34[4], 352.58 - 360.0, 1e-9);
  EXPECT_NEAR(table34[5], 1.87, 1e-9);
  EXPECT_TRUE(ValidateScenario(s).empty());
  EXPECT_EQ(s.workstation.parts.size(), 1U);
  EXPECT_EQ(s.workstation.patterns.size(), 5U);  // four markers and the plate stand
}

TEST(ScenarioTest, EmptyFileGivesDefaultsAndJsonRoundTrips) {
  const Scenario empty = ParseScenario("{}", "empty.json", {});
  EXPECT_EQ(ScenarioToJson(empty), ScenarioToJson(DefaultScenario()));
  Scenario changed = DefaultScenario();
  changed.seed = 99;
  changed.rig.right.distortion.k2 = 0.25;
  changed.workstation.patterns[1].marker_size_mm = 42.0;
  changed.lights.push_back({LightKind::kPoint, {0, 0, 1}, {0.1, 0.2, 0.9}, 0.5});
  const std::string json = ScenarioToJson(changed);
  const Scenario parsed = ParseScenario(json, "changed.json", {});
  EXPECT_EQ(parsed.seed, 99U);
  EXPECT_DOUBLE_EQ(parsed.rig.right.distortion.k2, 0.25);
  EXPECT_DOUBLE_EQ(parsed.workstation.patterns[1].marker_size_mm, 42.0);
  ASSERT_EQ(parsed.lights.size(), 2U);
  EXPECT_EQ(parsed.lights[1].kind, LightKind::kPoint);
  EXPECT_NEAR(parsed.lights[1].position_m.y(), 0.2, 1e-12);
  // Poses go through mm and degrees: equal to rounding.
  EXPECT_TRUE(parsed.rig.left_from_right.IsApprox(changed.rig.left_from_right, 1e-12, 1e-12));
  EXPECT_TRUE(parsed.workstation.parts[0].world_from_object.IsApprox(
      changed.workstation.parts[0].world_from_object, 1e-12, 1e-12));
  EXPECT_EQ(parsed.workstation.parts[0].real_model, "builtin:demo_real");
  EXPECT_EQ(parsed.workstation.patterns.size(), changed.workstation.patterns.size());
}

TEST(ScenarioTest, PartialObjectsKeepTheOtherDefaults) {
  const Scenario s =
      ParseScenario(R"({"cameras": {"left": {"f_number": 8}}, "seed": 5})", "p.json", {});
  EXPECT_DOUBLE_EQ(s.rig.left.f_number, 8.0);
  EXPECT_DOUBLE_EQ(s.rig.left.focal_length_mm, 12.5);
  EXPECT_DOUBLE_EQ(s.rig.left.distortion.k1, DefaultScenario().rig.left.distortion.k1);
  EXPECT_EQ(s.seed, 5U);
}

TEST(ScenarioTest, RobotAndDockingSectionsParseIntoTheirOptions) {
  const Scenario s = ParseScenario(
      R"({"robot": {"repeatability_mm": 0.2, "wrist_axis_tilt_sigma_deg": 0.5, "perfect": true},
          "docking": {"rotation_spread_deg": 3}})",
      "r.json", {});
  EXPECT_DOUBLE_EQ(s.robot.repeatability_mm, 0.2);
  EXPECT_DOUBLE_EQ(s.robot.wrist_axis_tilt_sigma_deg, 0.5);
  EXPECT_TRUE(s.robot.perfect);
  EXPECT_DOUBLE_EQ(s.robot.max_speed_m_s, RobotErrorOptions{}.max_speed_m_s);
  EXPECT_DOUBLE_EQ(s.docking.rotation_spread_deg, 3.0);
  EXPECT_NE(ParseError(R"({"robot": {"max_speed_m_s": 0}})")
                .find("robot.max_speed_m_s: must be > 0, got 0"),
            std::string::npos);
  EXPECT_NE(
      ParseError(R"({"robot": {"payload_kg": 12}})").find("robot.payload_kg: must be in [0, 10]"),
      std::string::npos);
  EXPECT_NE(ParseError(R"({"docking": {"tilt_spread_deg": -1}})")
                .find("docking.tilt_spread_deg: must be >= 0, got -1"),
            std::string::npos);
}

TEST(ScenarioBadInputTest, OutOfRangeValueNamesTheField) {
  const std::string e = ParseError(R"({"cameras": {"left": {"focal_length_mm": -3}}})");
  EXPECT_NE(e.find("test.json: cameras.left.focal_length_mm: must be > 0, got -3"),
            std::string::npos)
      << e;
}

TEST(ScenarioBadInputTest, UnknownFieldsAreRejectedWithTheirPath) {
  const std::string e = ParseError(R"({"cameras": {"left": {"focal_lenght_mm": 12}}, "sed": 1})");
  EXPECT_NE(e.find("cameras.left.focal_lenght_mm: unknown field"), std::string::npos) << e;
  EXPECT_NE(e.find("sed: unknown field"), std::string::npos) << e;
  EXPECT_NE(e.find("2 problems"), std::string::npos) << e;
}

TEST(ScenarioBadInputTest, WrongTypesAndEnumsNameTheField) {
  EXPECT_NE(ParseError(R"({"noise": {"read_noise_dn": "x"}})")
                .find("noise.read_noise_dn: must be a number, got \"x\""),
            std::string::npos);
  EXPECT_NE(ParseError(R"({"noise": {"enabled": 1}})").find("noise.enabled: must be true or false"),
            std::string::npos);
  EXPECT_NE(ParseError(R"({"cameras": {"left": {"width_px": 100.5}}})")
                .find("cameras.left.width_px: must be an integer"),
            std::string::npos);
  EXPECT_NE(ParseError(R"({"lights": [{"kind": "spot"}]})")
                .find("lights[0].kind: must be one of directional, point, got \"spot\""),
            std::string::npos);
  EXPECT_NE(ParseError(R"({"seed": -1})").find("seed: must be an integer >= 0"), std::string::npos);
  EXPECT_NE(ParseError(R"({"cameras": []})").find("cameras: must be a JSON object"),
            std::string::npos);
  EXPECT_NE(ParseError("[1]").find("(top level): must be a JSON object"), std::string::npos);
  EXPECT_NE(ParseError("{").find("test.json: not valid JSON"), std::string::npos);
}

TEST(ScenarioBadInputTest, PosesAndVectorsAreChecked) {
  EXPECT_NE(ParseError(R"({"view_world_from_camera": {"xyz_mm": [1, 2]}})")
                .find("view_world_from_camera.xyz_mm: must be an array of 3 numbers"),
            std::string::npos);
  EXPECT_NE(ParseError(R"({"view_world_from_camera": {"xyz": [1, 2, 3]}})")
                .find("view_world_from_camera.xyz: unknown field"),
            std::string::npos);
  EXPECT_NE(ParseError(R"({"lights": [{"direction": [0, 0, 0]}]})")
                .find("lights[0].direction: must not be zero"),
            std::string::npos);
}

TEST(ScenarioBadInputTest, ArrayElementsAndCrossChecksNameTheField) {
  const std::string e = ParseError(R"({"workstation": {"patterns": [
      {"name": "a", "kind": "square_marker", "marker_size_mm": 0},
      {"name": "b", "kind": "calibration_plate", "plate": {"pitch_mm": 30}}]}})");
  EXPECT_NE(e.find("workstation.patterns[0].marker_size_mm: must be > 0, got 0"), std::string::npos)
      << e;
  const std::string dup = ParseError(R"({"workstation": {"patterns": [
      {"name": "a"}, {"name": "a"}]}})");
  EXPECT_NE(dup.find("workstation.patterns[1].name: must be unique"), std::string::npos) << dup;
  const std::string plate = ParseError(R"({"workstation": {"patterns": [
      {"name": "b", "kind": "calibration_plate", "plate": {"pitch_mm": 30}}]}})");
  EXPECT_NE(plate.find("workstation.patterns[0].plate.frame_size_mm: must leave room"),
            std::string::npos)
      << plate;
  const std::string size = ParseError(R"({"cameras": {"right": {"width_px": 1280}}})");
  EXPECT_NE(size.find("cameras.right.width_px: both cameras must have the same size"),
            std::string::npos)
      << size;
  const std::string focus = ParseError(R"({"cameras": {"left": {"focus_distance_mm": 10}}})");
  EXPECT_NE(focus.find("cameras.left.focus_distance_mm: must exceed focal_length_mm"),
            std::string::npos)
      << focus;
}

TEST(ScenarioBadInputTest, MissingFileIsAnEnvironmentError) {
  EXPECT_THROW(LoadScenario("/nonexistent/scenario.json"), EnvironmentError);
}

TEST(ScenarioTest, SetResolutionKeepsTheFieldOfView) {
  Scenario s = DefaultScenario();
  const CameraModel full = s.rig.left.Model();
  SetResolution(s, 320, 256);
  const CameraModel small = s.rig.left.Model();
  EXPECT_EQ(small.width(), 320);
  const Eigen::Vector3d p(0.12, -0.08, 0.45);
  const Eigen::Vector2d a = *full.Project(p);
  const Eigen::Vector2d b = *small.Project(p);
  // Pixel edges map onto each other: (u + 0.5) scales by 1/8.
  EXPECT_NEAR((b.x() + 0.5) * 8.0, a.x() + 0.5, 1e-9);
  EXPECT_NEAR((b.y() + 0.5) * 8.0, a.y() + 0.5, 1e-9);
  EXPECT_THROW(SetResolution(s, 320, 320), std::invalid_argument);
}

TEST(ScenarioTest, SchemaDocumentIsInSyncWithTheCode) {
  const std::filesystem::path doc =
      std::filesystem::path(WAYMARK_SOURCE_DIR) / "docs" / "scenario.md";
  std::ifstream in(doc);
  ASSERT_TRUE(in) << doc;
  std::stringstream text;
  text << in.rdbuf();
  const std::string table = ScenarioSchemaMarkdown();
  EXPECT_NE(text.str().find(table), std::string::npos)
      << "docs/scenario.md does not contain the current field table; regenerate it with "
         "`waymark-cli sim schema`";
  // Every field has a meaning.
  std::istringstream rows(table);
  std::string row;
  int count = 0;
  while (std::getline(rows, row)) {
    if (row.rfind("| `", 0) != 0) continue;
    ++count;
    EXPECT_NE(row.substr(row.size() - 4), "|  |") << row;
  }
  EXPECT_GT(count, 80);
}

}  // namespace
}  // namespace waymark::sim

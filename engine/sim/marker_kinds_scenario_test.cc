// SPDX-License-Identifier: GPL-3.0-or-later
// Scenario pattern kinds "apriltag", "aruco" and "qrcm": the baseline and QR-code markers of
// engine/pattern, with their family / dictionary and id checked when the file is read.
#include <gtest/gtest.h>

#include "engine/pattern/baseline_markers.h"
#include "engine/pattern/qrcm_marker.h"
#include "engine/sim/scenario.h"
#include "engine/sim/scene.h"

namespace waymark::sim {
namespace {

std::string OnePattern(const std::string& fields) {
  return R"({"workstation": {"patterns": [{"name": "m", )" + fields + "}]}}";
}

// The message of the bad-input error that parsing `json` throws ("" when it parses).
std::string ParseProblem(const std::string& json) {
  try {
    (void)ParseScenario(json, "bad.json", {});
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(MarkerKindsScenarioTest, EachKindBuildsItsMarkerWithCornersOrTilesAtTheGivenSize) {
  const Scenario s = ParseScenario(
      R"({"workstation": {"patterns": [
          {"name": "tag", "kind": "apriltag", "family": "tag36h11", "marker_id": 586,
           "marker_size_mm": 40, "marker_tolerance_mm": 0},
          {"name": "aru", "kind": "aruco", "dictionary": "DICT_4X4_50", "marker_id": 49,
           "marker_size_mm": 50, "marker_tolerance_mm": 0},
          {"name": "qr", "kind": "qrcm", "marker_id": 99999, "marker_size_mm": 80,
           "marker_tolerance_mm": 0.1}]}})",
      "kinds.json", {});
  ASSERT_EQ(s.workstation.patterns.size(), 3u);
  EXPECT_EQ(s.workstation.patterns[0].kind, PatternKind::kAprilTag);
  EXPECT_EQ(s.workstation.patterns[1].kind, PatternKind::kAruco);
  EXPECT_EQ(s.workstation.patterns[1].dictionary, "DICT_4X4_50");
  EXPECT_EQ(s.workstation.patterns[2].kind, PatternKind::kQrcm);
  const Scene scene = BuildScene(s);
  const ScenePlane* tag = scene.FindPlane("tag");
  ASSERT_NE(tag, nullptr);
  EXPECT_EQ(tag->pattern.name(), "apriltag_586");
  // corner_2 is the (+x, +y) corner of the black border: half the marker size.
  const auto tag_corner = tag->pattern.FindFeaturePoint("corner_2");
  ASSERT_TRUE(tag_corner.has_value());
  EXPECT_NEAR(tag_corner->nominal.x(), 0.020, 1e-12);
  EXPECT_NEAR(tag_corner->nominal.y(), 0.020, 1e-12);
  // The same cells as the pattern module builds for the detectors and sheets.
  const pattern::PlanarPattern direct = pattern::MakeAprilTagPattern(586, 40.0, 0.0, 0);
  EXPECT_EQ(tag->pattern.shapes().size(), direct.shapes().size());
  const ScenePlane* aruco = scene.FindPlane("aru");
  ASSERT_NE(aruco, nullptr);
  EXPECT_EQ(aruco->pattern.name(), "aruco_49");
  const auto aruco_corner = aruco->pattern.FindFeaturePoint("corner_0");
  ASSERT_TRUE(aruco_corner.has_value());
  EXPECT_NEAR(aruco_corner->nominal.x(), -0.025, 1e-12);
  const pattern::PlanarPattern aruco_direct =
      pattern::MakeArucoPattern(pattern::ArucoDictionary::k4x4_50, 49, 50.0, 0.0, 0);
  EXPECT_EQ(aruco->pattern.shapes().size(), aruco_direct.shapes().size());
  const ScenePlane* qr = scene.FindPlane("qr");
  ASSERT_NE(qr, nullptr);
  EXPECT_EQ(qr->pattern.name(), "qrcm_99999");
  const auto diag = qr->pattern.FindFeaturePoint("diag");
  ASSERT_TRUE(diag.has_value());
  EXPECT_NEAR(diag->nominal.x(), pattern::kQrcmCornerOffsetFraction * 0.080, 1e-12);
  // The print tolerance moves each tile by at most half of it.
  EXPECT_LE((diag->truth - diag->nominal).norm(), 0.5e-4 + 1e-12);
  // The JSON round trip keeps kinds, family and dictionary.
  const std::string written = ScenarioToJson(s);
  const Scenario again = ParseScenario(written, "again.json", {});
  ASSERT_EQ(again.workstation.patterns.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(again.workstation.patterns[i].kind, s.workstation.patterns[i].kind);
    EXPECT_EQ(again.workstation.patterns[i].marker_id, s.workstation.patterns[i].marker_id);
    EXPECT_EQ(again.workstation.patterns[i].family, s.workstation.patterns[i].family);
    EXPECT_EQ(again.workstation.patterns[i].dictionary, s.workstation.patterns[i].dictionary);
  }
  EXPECT_EQ(PatternKindName(PatternKind::kAprilTag), "apriltag");
  EXPECT_EQ(PatternKindName(PatternKind::kAruco), "aruco");
  EXPECT_EQ(PatternKindName(PatternKind::kQrcm), "qrcm");
}

TEST(MarkerKindsScenarioTest, UnknownFamilyOrDictionaryNamesTheFieldAndTheSupportedOnes) {
  const std::string family =
      ParseProblem(OnePattern(R"("kind": "apriltag", "family": "tag25h9", "marker_id": 1)"));
  EXPECT_NE(family.find("bad.json: workstation.patterns[0].family: unknown AprilTag family "
                        "\"tag25h9\" (supported: tag36h11)"),
            std::string::npos)
      << family;
  const std::string dictionary =
      ParseProblem(OnePattern(R"("kind": "aruco", "dictionary": "DICT_7X7_1000", "marker_id": 1)"));
  EXPECT_NE(dictionary.find("workstation.patterns[0].dictionary: unknown or unsupported ArUco "
                            "dictionary \"DICT_7X7_1000\" (supported: DICT_4X4_50, "
                            "DICT_5X5_100, DICT_6X6_250)"),
            std::string::npos)
      << dictionary;
  // An empty name is refused by the walk itself.
  EXPECT_NE(ParseProblem(OnePattern(R"("kind": "aruco", "dictionary": "")"))
                .find("workstation.patterns[0].dictionary: must not be empty"),
            std::string::npos);
  // A wrong type names the field too.
  EXPECT_NE(ParseProblem(OnePattern(R"("kind": "apriltag", "family": 36)"))
                .find("workstation.patterns[0].family: must be a string"),
            std::string::npos);
  EXPECT_NE(ParseProblem(OnePattern(R"("kind": "april")")).find("one of calibration_plate"),
            std::string::npos);
}

TEST(MarkerKindsScenarioTest, IdsOutsideTheKindsTablesNameTheFieldTheRangeAndTheValue) {
  struct Case {
    std::string fields;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {R"("kind": "apriltag", "marker_id": 587)",
       "workstation.patterns[0].marker_id: kind apriltag (tag36h11) has ids 0..586, got 587"},
      {R"("kind": "aruco", "marker_id": 250)",
       "workstation.patterns[0].marker_id: kind aruco (DICT_6X6_250) has ids 0..249, got 250"},
      {R"("kind": "aruco", "dictionary": "DICT_4X4_50", "marker_id": 50)",
       "marker_id: kind aruco (DICT_4X4_50) has ids 0..49, got 50"},
      {R"("kind": "qrcm", "marker_id": 100000)",
       "marker_id: kind qrcm (the id CodeX carries) has ids 0..99999, got 100000"},
      {R"("kind": "square_marker", "marker_id": 1000)",
       "marker_id: kind square_marker (ARToolKit code table) has ids 0..999, got 1000"},
  };
  for (const Case& c : cases) {
    const std::string problem = ParseProblem(OnePattern(c.fields));
    EXPECT_NE(problem.find(c.expected), std::string::npos) << c.fields << "\n" << problem;
  }
  // Every problem at once: two bad markers give two problems.
  const std::string both = ParseProblem(R"({"workstation": {"patterns": [
      {"name": "a", "kind": "apriltag", "marker_id": 600},
      {"name": "b", "kind": "aruco", "dictionary": "nope"}]}})");
  EXPECT_NE(both.find("2 problems"), std::string::npos) << both;
  EXPECT_NE(both.find("patterns[0].marker_id"), std::string::npos) << both;
  EXPECT_NE(both.find("patterns[1].dictionary"), std::string::npos) << both;
  // ValidateScenario (scenarios built in code) gives the same checks.
  Scenario s = DefaultScenario();
  PatternPlacement m;
  m.name = "tag";
  m.kind = PatternKind::kAprilTag;
  m.marker_id = 587;
  s.workstation.patterns = {m};
  const auto problems = ValidateScenario(s);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0],
            "workstation.patterns[0].marker_id: kind apriltag (tag36h11) has ids 0..586, got 587");
  EXPECT_THROW(BuildScene(s), std::invalid_argument);
}

}  // namespace
}  // namespace waymark::sim

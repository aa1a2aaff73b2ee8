// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/calibration/plate.h"

#include <gtest/gtest.h>

#include <fstream>

#include "engine/core/errors.h"

namespace waymark::calibration {
namespace {

std::filesystem::path Write(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("waymark_plate_" + name);
  std::ofstream(path) << text;
  return path;
}

TEST(CirclePlate, DefaultIsTheThesisPlate) {
  const CirclePlate plate;
  EXPECT_TRUE(plate.Validate().empty());
  const auto marks = plate.MarkCentres();
  ASSERT_EQ(marks.size(), 49u);
  EXPECT_NEAR(marks[0].x(), -0.0375, 1e-15);  // id 0 at (-x, -y)
  EXPECT_NEAR(marks[0].y(), -0.0375, 1e-15);
  EXPECT_NEAR(marks[1].x() - marks[0].x(), 0.0125, 1e-15);  // ids run along x first
  EXPECT_NEAR(marks[24].norm(), 0.0, 1e-15);                // centre mark at the origin
  const auto p = plate.MeasurementPoints();
  EXPECT_NEAR((p[1] - p[0]).norm(), 0.1125, 1e-15);  // P0/P1: 112.5 mm as in Table 8
  EXPECT_NEAR((p[2] - p[0]).norm(), 0.1125, 1e-15);
  EXPECT_NEAR((p[3] - p[1]).norm(), 0.1125, 1e-15);
}

TEST(CirclePlate, ShippedFileRoundTrips) {
  const CirclePlate shipped =
      LoadCirclePlate(std::filesystem::path(WAYMARK_TEST_RESOURCES) / "plates" / "halcon_7x7.json");
  const CirclePlate defaults;
  EXPECT_EQ(shipped.rows, defaults.rows);
  EXPECT_DOUBLE_EQ(shipped.pitch_m, defaults.pitch_m);
  EXPECT_DOUBLE_EQ(shipped.frame_size_m, defaults.frame_size_m);
  const auto again = LoadCirclePlate(Write("round.json", ToJson(shipped)));
  EXPECT_EQ(again.cols, shipped.cols);
  EXPECT_DOUBLE_EQ(again.mark_diameter_m, shipped.mark_diameter_m);
}

TEST(CirclePlate, BadFilesNameTheField) {
  auto message = [](const std::string& text) -> std::string {
    try {
      LoadCirclePlate(Write("bad.json", text));
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  const std::string base = R"("type": "circle_marks", "rows": 7, "cols": 7, "pitch_mm": 12.5,
      "mark_diameter_mm": 6.25, "frame_size_mm": 112.5, "frame_width_mm": 3.125, "tolerance_mm": 0.03)";
  EXPECT_EQ(message("{" + base + "}"), "");
  EXPECT_NE(message("{" + base + R"(, "colour": 1})").find("unknown field 'colour'"),
            std::string::npos);
  EXPECT_NE(message(R"({"type": "chessboard"})").find(".type"), std::string::npos);
  std::string no_pitch = base;
  no_pitch.replace(no_pitch.find("\"pitch_mm\": 12.5,"), 17, "");
  EXPECT_NE(message("{" + no_pitch + "}").find(".pitch_mm: missing"), std::string::npos);
  std::string big_marks = base;
  big_marks.replace(big_marks.find("6.25"), 4, "13.0");
  EXPECT_NE(message("{" + big_marks + "}").find("mark_diameter_mm = 13"), std::string::npos);
  // Every problem of the plate at once, not only the first (ThrowIfProblems).
  std::string two_bad = big_marks;
  two_bad.replace(two_bad.find("\"rows\": 7"), 9, "\"rows\": 1");
  const std::string both = message("{" + two_bad + "}");
  EXPECT_NE(both.find("rows = 1: must be >= 2; "), std::string::npos) << both;
  EXPECT_NE(both.find("; mark_diameter_mm = 13"), std::string::npos) << both;
  EXPECT_THROW(LoadCirclePlate("/nonexistent/plate.json"), EnvironmentError);
}

}  // namespace
}  // namespace waymark::calibration

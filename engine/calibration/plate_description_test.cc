// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/calibration/plate_description.h"

#include <gtest/gtest.h>

#include <fstream>

#include "engine/core/errors.h"

namespace waymark::calibration {
namespace {

const std::filesystem::path kPlates = std::filesystem::path(WAYMARK_TEST_RESOURCES) / "plates";

// The message of the invalid_argument that parsing `text` throws ("" when it does not throw).
std::string ParseError(const std::string& text) {
  try {
    ParsePlateDescription(text, "bad.json");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(PlateDescription, TheShippedFilesLoad) {
  const PlateDescription circle = LoadPlateDescription(kPlates / "halcon_7x7.json");
  EXPECT_EQ(circle.kind, PlateKind::kCircleMarks);
  EXPECT_EQ(circle.Points().size(), 49u);
  EXPECT_NEAR(circle.circle.pitch_m, 0.0125, 1e-12);

  const PlateDescription chess = LoadPlateDescription(kPlates / "chessboard_9x6.json");
  EXPECT_EQ(chess.kind, PlateKind::kChessboard);
  EXPECT_EQ(chess.name(), "chessboard_9x6");
  const auto corners = chess.Points();
  ASSERT_EQ(corners.size(), 40u);
  EXPECT_NEAR(corners[1].x() - corners[0].x(), 0.02, 1e-12);  // ids run along x first
  EXPECT_NEAR(corners[8].y() - corners[0].y(), 0.02, 1e-12);
  EXPECT_NEAR(corners[0].x(), -0.07, 1e-12);  // centred on the squares
  EXPECT_NEAR(corners[0].y(), -0.04, 1e-12);

  const PlateDescription charuco = LoadPlateDescription(kPlates / "charuco_5x7.json");
  EXPECT_EQ(charuco.kind, PlateKind::kCharuco);
  EXPECT_EQ(charuco.charuco.dictionary, "DICT_4X4_50");
  EXPECT_EQ(charuco.Points().size(), 24u);
  EXPECT_NEAR(charuco.charuco.marker_m, 0.022, 1e-12);
  EXPECT_NEAR(charuco.tolerance_m(), 0.00003, 1e-12);
}

TEST(PlateDescription, RoundTripsThroughJson) {
  for (const char* file : {"halcon_7x7.json", "chessboard_9x6.json", "charuco_5x7.json",
                           "chessboard_8x12.json", "charuco_apriltag_5x7.json"}) {
    const PlateDescription a = LoadPlateDescription(kPlates / file);
    const PlateDescription b = ParsePlateDescription(ToJson(a), "round trip");
    EXPECT_EQ(ToJson(a), ToJson(b)) << file;
    EXPECT_EQ(a.Points().size(), b.Points().size()) << file;
  }
}

TEST(PlateDescriptionBadInput, EveryProblemNamesItsField) {
  const std::string chess_head = R"({"type": "chessboard", "squares_x": 9, "squares_y": 6, )";
  EXPECT_NE(ParseError(chess_head + R"("square_mm": -2, "tolerance_mm": 0.03})")
                .find("bad.json: square_mm: must be > 0, got -2"),
            std::string::npos);
  EXPECT_NE(ParseError(chess_head + R"("tolerance_mm": 0.03})").find("square_mm: missing"),
            std::string::npos);
  EXPECT_NE(ParseError(chess_head + R"("square_mm": "20", "tolerance_mm": 0.03})")
                .find("square_mm: expected a number"),
            std::string::npos);
  EXPECT_NE(ParseError(chess_head + R"("square_mm": 20, "tolerance_mm": 0.03, "colour": 1})")
                .find("colour: unknown field"),
            std::string::npos);
  EXPECT_NE(ParseError(R"({"type": "chessboard", "squares_x": 9.5, "squares_y": 6,
                           "square_mm": 20, "tolerance_mm": 0.03})")
                .find("squares_x: expected an integer"),
            std::string::npos);
  EXPECT_NE(ParseError(R"({"type": "chessboard", "squares_x": 8, "squares_y": 6,
                           "square_mm": 20, "tolerance_mm": 0.03, "orientation": "upright"})")
                .find("orientation: expected one of \"automatic\", \"first_view\", \"x_right\", "
                      "\"x_left\", \"x_up\", \"x_down\", got \"upright\""),
            std::string::npos);
  EXPECT_NE(ParseError(R"({"type": "chessboard", "squares_x": 9, "squares_y": 6,
                           "square_mm": 20, "tolerance_mm": 0.03, "orientation": "x_right"})")
                .find("orientation: a board of 9 x 6 squares (one count even, one odd) is "
                      "oriented by its printed dark corner square; remove the field"),
            std::string::npos);
  EXPECT_NE(ParseError(R"({"type": "charuco", "squares_x": 5, "squares_y": 7, "square_mm": 30,
                           "marker_mm": 22, "dictionary": "DICT_4X4_51", "tolerance_mm": 0.03})")
                .find("dictionary: must be one of DICT_4X4_50"),
            std::string::npos);
  EXPECT_NE(ParseError(R"({"type": "charuco", "squares_x": 5, "squares_y": 7, "square_mm": 30,
                           "marker_mm": 31, "dictionary": "DICT_4X4_50", "tolerance_mm": 0.03})")
                .find("marker_mm: must be > 0 and smaller than square_mm"),
            std::string::npos);
  EXPECT_NE(ParseError(R"({"type": "circle_marks", "rows": 7, "cols": 7, "pitch_mm": 12.5,
                           "mark_diameter_mm": 13, "frame_size_mm": 112.5,
                           "frame_width_mm": 3.125, "tolerance_mm": 0.03})")
                .find("mark_diameter_mm"),
            std::string::npos);
  EXPECT_NE(ParseError(R"({"type": "hexagons"})").find("type: expected \"circle_marks\""),
            std::string::npos);
  EXPECT_NE(ParseError(R"({"squares_x": 9})").find("type: missing"), std::string::npos);
  EXPECT_NE(ParseError("[1, 2]").find("expected a JSON object"), std::string::npos);
  EXPECT_NE(ParseError("{not json").find("not valid JSON"), std::string::npos);
  // Several problems are reported together.
  const std::string both = ParseError(R"({"type": "chessboard", "squares_x": 9, "squares_y": 6,
                                          "tolerance_mm": 0.03, "extra": 1})");
  EXPECT_NE(both.find("square_mm: missing"), std::string::npos) << both;
  EXPECT_NE(both.find("extra: unknown field"), std::string::npos) << both;
}

TEST(PlateDescription, SameParityChessboardsAreAcceptedAndSayWhatOrientsThem) {
  const PlateDescription shipped = LoadPlateDescription(kPlates / "chessboard_8x12.json");
  EXPECT_EQ(shipped.chessboard.orientation, ChessboardOrientation::kFirstView);
  EXPECT_EQ(shipped.Points().size(), 77u);
  EXPECT_EQ(shipped.chessboard.SymmetryDeg(), 180);
  EXPECT_NE(shipped.chessboard.OrientationText().find(
                "looks the same turned by 180 degrees (12 x 8 squares)"),
            std::string::npos)
      << shipped.chessboard.OrientationText();
  EXPECT_NE(shipped.chessboard.OrientationText().find("comes from the first view"),
            std::string::npos);
  // No orientation field: the views orient it too.
  const PlateDescription bare = ParsePlateDescription(
      R"({"type": "chessboard", "squares_x": 8, "squares_y": 6, "square_mm": 20,
          "tolerance_mm": 0.03})",
      "bare.json");
  EXPECT_EQ(bare.chessboard.orientation, ChessboardOrientation::kAutomatic);
  EXPECT_EQ(bare.chessboard.EffectiveOrientation(), ChessboardOrientation::kFirstView);
  const PlateDescription stated = ParsePlateDescription(
      R"({"type": "chessboard", "squares_x": 7, "squares_y": 9, "square_mm": 20,
          "tolerance_mm": 0.03, "orientation": "x_down"})",
      "stated.json");
  EXPECT_EQ(stated.chessboard.EffectiveOrientation(), ChessboardOrientation::kXDown);
  EXPECT_NE(stated.chessboard.OrientationText().find("as the plate file states, its x axis"),
            std::string::npos);
  EXPECT_NE(ToJson(stated).find("\"orientation\": \"x_down\""), std::string::npos);
  // A square board of odd counts also looks the same turned by 90 degrees.
  ChessboardPlate square;
  square.squares_x = 7;
  square.squares_y = 7;
  EXPECT_EQ(square.SymmetryDeg(), 90);
  square.squares_x = square.squares_y = 8;
  EXPECT_EQ(square.SymmetryDeg(), 180);
  // The printed corner orients a board of different parity.
  EXPECT_EQ(ChessboardPlate{}.SymmetryDeg(), 360);
  EXPECT_EQ(ChessboardPlate{}.EffectiveOrientation(), ChessboardOrientation::kAutomatic);
  EXPECT_NE(ChessboardPlate{}.OrientationText().find("dark corner square"), std::string::npos);
}

TEST(PlateDescription, AprilTagDictionariesAreAccepted) {
  const PlateDescription april = LoadPlateDescription(kPlates / "charuco_apriltag_5x7.json");
  EXPECT_EQ(april.charuco.dictionary, "DICT_APRILTAG_36h11");
  for (const char* name :
       {"DICT_APRILTAG_16h5", "DICT_APRILTAG_25h9", "DICT_APRILTAG_36h10", "DICT_APRILTAG_36h11"}) {
    const PlateDescription p = ParsePlateDescription(
        std::string(R"({"type": "charuco", "squares_x": 5, "squares_y": 7, "square_mm": 30,
                        "marker_mm": 22, "tolerance_mm": 0.03, "dictionary": ")") +
            name + "\"}",
        "april.json");
    EXPECT_EQ(p.charuco.dictionary, name);
  }
}

TEST(PlateDescriptionBadInput, ABadDictionaryNameListsTheAcceptedNames) {
  try {
    ParsePlateDescription(R"({"type": "charuco", "squares_x": 5, "squares_y": 7, "square_mm": 30,
                             "marker_mm": 22, "dictionary": "DICT_APRILTAG_36h12",
                             "tolerance_mm": 0.03})",
                          "bad.json");
    FAIL() << "a bad dictionary name was accepted";
  } catch (const BadInput& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find(".cc:"), std::string::npos) << what;  // no source location for people
    EXPECT_NE(what.find("bad.json: dictionary: must be one of DICT_4X4_50, DICT_4X4_100"),
              std::string::npos)
        << what;
    for (const char* name : {"DICT_ARUCO_ORIGINAL", "DICT_APRILTAG_16h5", "DICT_APRILTAG_25h9",
                             "DICT_APRILTAG_36h10", "DICT_APRILTAG_36h11"}) {
      EXPECT_NE(what.find(name), std::string::npos) << name << " missing from: " << what;
    }
    EXPECT_NE(what.find("got \"DICT_APRILTAG_36h12\""), std::string::npos) << what;
  }
}

TEST(PlateDescriptionBadInput, UnreadableFileIsAnEnvironmentError) {
  EXPECT_THROW(LoadPlateDescription("/nonexistent/plate.json"), EnvironmentError);
}

}  // namespace
}  // namespace waymark::calibration

// SPDX-License-Identifier: GPL-3.0-or-later
// Every options check of the markers module ends the one way (ThrowIfProblems): BadInput with
// every problem of Validate(), in order, not only the first.
#include <gtest/gtest.h>

#include <functional>

#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/markers/apriltag_detector.h"
#include "engine/markers/aruco_detector.h"
#include "engine/markers/fpm_detector.h"
#include "engine/markers/marker_sheet.h"
#include "engine/markers/qrcm_detector.h"
#include "engine/markers/stereo_pose.h"

namespace waymark::markers {
namespace {

// The message of the BadInput `f` throws; "" when it throws nothing (or something else).
std::string BadInputMessage(const std::function<void()>& f) {
  try {
    f();
  } catch (const BadInput& e) {
    return e.what();
  }
  return "";
}

void ExpectEveryProblem(const std::string& what, const std::vector<std::string>& problems,
                        const std::function<void()>& f) {
  ASSERT_GE(problems.size(), 2u) << what << ": the test needs at least two problems";
  EXPECT_EQ(BadInputMessage(f), what + ": " + Join(problems, "; "));
}

TEST(OptionChecks, DetectorsNameEveryProblem) {
  AprilTagDetectorOptions apriltag;
  apriltag.marker_size_m = 0.0;
  apriltag.threads = 0;
  ExpectEveryProblem("AprilTagDetectorOptions", apriltag.Validate(),
                     [&] { AprilTagDetector detector(apriltag); });

  ArucoDetectorOptions aruco;
  aruco.marker_size_m = -1.0;
  aruco.max_corrected_bits = -1;
  ExpectEveryProblem("ArucoDetectorOptions", aruco.Validate(),
                     [&] { ArucoDetector detector(aruco); });

  FpmDetectorOptions fpm;
  fpm.marker_size_m = 0.0;
  fpm.min_code_probability = 2.0;
  ExpectEveryProblem("FpmDetectorOptions", fpm.Validate(), [&] { FpmDetector detector(fpm); });

  QrcmDetectorOptions qrcm;
  qrcm.ids = {-3};
  qrcm.min_convexity = 0.0;
  ExpectEveryProblem("QrcmDetectorOptions", qrcm.Validate(), [&] { QrcmDetector detector(qrcm); });
}

TEST(OptionChecks, PosesAndSheetsNameEveryProblem) {
  const FpmDetector detector;
  StereoPoseOptions stereo;
  stereo.max_epipolar_px = 0.0;
  stereo.min_points = 2;
  ExpectEveryProblem("StereoPoseOptions", stereo.Validate(),
                     [&] { DetectStereo(detector, FramePair{}, StereoRig{}, stereo); });

  MarkerSheetOptions sheet;
  sheet.ids = {5};
  sheet.size_mm = -2.0;
  sheet.ruler_length_mm = 0.0;
  ExpectEveryProblem("marker sheet", sheet.Validate(), [&] { BuildMarkerSheet(sheet); });
}

}  // namespace
}  // namespace waymark::markers

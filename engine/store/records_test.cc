// SPDX-License-Identifier: GPL-3.0-or-later
// Record validation names the field; times round-trip through their text form.
#include "engine/store/records.h"

#include <gtest/gtest.h>

#include <random>

#include "engine/store/store_test_util.h"

namespace waymark::store {
namespace {

bool Mentions(const std::vector<std::string>& problems, const std::string& text) {
  for (const auto& p : problems) {
    if (p.find(text) != std::string::npos) return true;
  }
  return false;
}

TEST(Records, UtcTextRoundTrips) {
  const TimePoint t(std::chrono::microseconds(1'781'338'021'123'456LL));
  EXPECT_EQ(FormatUtc(t), "2026-06-13T08:07:01.123456Z");
  EXPECT_EQ(ParseUtc(FormatUtc(t)), t);
  const TimePoint before_epoch(std::chrono::microseconds(-1));
  EXPECT_EQ(FormatUtc(before_epoch), "1969-12-31T23:59:59.999999Z");
  EXPECT_EQ(ParseUtc(FormatUtc(before_epoch)), before_epoch);
}

TEST(Records, BadUtcTextIsRejected) {
  EXPECT_THROW(ParseUtc("2026-06-13 08:07:01"), std::invalid_argument);
  EXPECT_THROW(ParseUtc("2026-13-13T08:07:01.123456Z"), std::invalid_argument);
  EXPECT_THROW(ParseUtc("2026-06-13T08:07:01.123456+"), std::invalid_argument);
}

TEST(Records, MapProblemsNameTheirFields) {
  std::mt19937_64 rng(7);
  testing::SampleSetup setup{WorkstationId(1), CadModelId(2), {MarkerId(3), MarkerId(4)}, {1, 2}};
  MapRecord map = testing::MakeSampleMap(setup, rng, 3, 10);
  EXPECT_TRUE(Validate(map).empty());

  map.name.clear();
  map.object_model = CadModelId();
  map.quality.accepted_view_count = 9;
  map.quality.rms_rotation_deg = -1.0;
  map.observations[3].rejection_reason.clear();  // index 3 is rejected
  map.observations[0].image = "not-a-hash";
  map.markers[1].marker = map.markers[0].marker;
  map.observations[1].camera_from_target =
      map.observations[1].camera_from_target.WithFrames(Frame::Base(), Frame::Marker(1));
  const auto problems = Validate(map);
  EXPECT_TRUE(Mentions(problems, "map.name is empty"));
  EXPECT_TRUE(Mentions(problems, "map.object_model is not set"));
  EXPECT_TRUE(Mentions(problems, "map.quality.accepted_view_count = 9"));
  EXPECT_TRUE(Mentions(problems, "map.quality.rms_rotation_deg"));
  EXPECT_TRUE(Mentions(problems, "map.observations[3].rejection_reason is empty"));
  EXPECT_TRUE(Mentions(problems, "map.observations[0].image = 'not-a-hash'"));
  EXPECT_TRUE(Mentions(problems, "map.markers[1].marker = 3: repeats markers[0]"));
  EXPECT_TRUE(Mentions(problems, "map.observations[1].camera_from_target has target frame base"));
  EXPECT_EQ(problems.size(), 8u);
}

TEST(Records, CalibrationProblemsNameTheirFields) {
  std::mt19937_64 rng(8);
  auto stereo = testing::MakeStereoCalibration(CameraRigId(1), rng, 4, NowUtc());
  EXPECT_TRUE(Validate(stereo).empty());
  stereo.rig = CameraRigId();
  stereo.left.width_px = 0;
  stereo.right.camera_matrix[8] = 2.0;
  stereo.views[2].view_index = stereo.views[0].view_index;
  stereo.views[0].accepted = true;
  stereo.views[0].rejection_reason = "blurred";
  const auto problems = Validate(stereo);
  EXPECT_TRUE(Mentions(problems, "stereo_calibration.rig is not set"));
  EXPECT_TRUE(Mentions(problems, "stereo_calibration.left size 0x2048"));
  EXPECT_TRUE(Mentions(
      problems,
      "stereo_calibration.right.camera_matrix[8]: K's bottom-right entry must be 1, got 2"));
  EXPECT_TRUE(Mentions(problems, "stereo_calibration.views[2].view_index = 0: repeats views[0]"));
  EXPECT_TRUE(Mentions(problems, "stereo_calibration.views[0].rejection_reason = 'blurred'"));

  auto hand_eye = testing::MakeHandEyeCalibration(RobotId(1), CameraRigId(2), rng, 3, NowUtc());
  EXPECT_TRUE(Validate(hand_eye).empty());
  hand_eye.flange_from_camera = hand_eye.flange_from_camera.inverse();  // camera_from_flange
  hand_eye.method.clear();
  const auto he_problems = Validate(hand_eye);
  EXPECT_TRUE(Mentions(he_problems, "hand_eye.flange_from_camera has target frame camera"));
  EXPECT_TRUE(Mentions(he_problems, "hand_eye.method is empty"));
}

// The one repeated-key check serves stereo views, hand-eye views and map markers alike: each
// repeated item is named once, with the first earlier item it repeats.
TEST(Records, RepeatedViewsAreNamedOnce) {
  std::mt19937_64 rng(9);
  auto hand_eye = testing::MakeHandEyeCalibration(RobotId(1), CameraRigId(2), rng, 3, NowUtc());
  ASSERT_EQ(hand_eye.views.size(), 3u);
  for (auto& view : hand_eye.views) view.view_index = 4;
  const auto problems = Validate(hand_eye);
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_EQ(problems[0], "hand_eye.views[1].view_index = 4: repeats views[0]");
  EXPECT_EQ(problems[1], "hand_eye.views[2].view_index = 4: repeats views[0]");

  auto stereo = testing::MakeStereoCalibration(CameraRigId(1), rng, 4, NowUtc());
  stereo.views[3].view_index = stereo.views[1].view_index;
  const auto stereo_problems = Validate(stereo);
  ASSERT_EQ(stereo_problems.size(), 1u);
  EXPECT_EQ(stereo_problems[0], "stereo_calibration.views[3].view_index = " +
                                    std::to_string(stereo.views[1].view_index) +
                                    ": repeats views[1]");
}

TEST(Records, NegativeCountsAreRejected) {
  JobStepRecord step;
  step.step_index = -1;
  step.support_point = -2;
  const auto problems = Validate(step);
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_EQ(problems[0], "job_step.step_index: must be >= 0, got -1");
  EXPECT_EQ(problems[1], "job_step.support_point: must be >= 0, got -2");
}

TEST(Records, SmallRecordProblems) {
  EXPECT_TRUE(Mentions(Validate(WorkstationRecord{}), "workstation.name is empty"));
  EXPECT_TRUE(Mentions(Validate(MarkerRecord{MarkerId(), "fpm", 3, 0.0}),
                       "marker.size_mm: must be finite and > 0, got 0"));
  EXPECT_TRUE(
      Mentions(Validate(CadModelRecord{CadModelId(), "abc", "a.stl", LengthUnit::kMetre, "a"}),
               "cad_model.content_hash = 'abc'"));
  EXPECT_TRUE(Mentions(Validate(RobotRecord{}), "robot.serial is empty"));
  EXPECT_TRUE(Mentions(Validate(CameraRigRecord{}), "camera_rig.serial is empty"));
  EXPECT_TRUE(Mentions(Validate(JobRecord{}), "job.workstation is not set"));
  JobStepRecord step;
  step.detection_ms = -3.0;
  step.base_from_flange_commanded = Pose::Identity(Frame::Base(), Frame::Tool());
  const auto problems = Validate(step);
  EXPECT_TRUE(Mentions(problems, "job_step.detection_ms: must be finite and >= 0, got -3"));
  EXPECT_TRUE(Mentions(problems, "job_step.base_from_flange_commanded has source frame tool"));
}

}  // namespace
}  // namespace waymark::store

// SPDX-License-Identifier: GPL-3.0-or-later
// Tests of the marker experiments' machinery (measurement plate, bench, clutter, options) and
// small end-to-end runs with every detector in the build (full-size runs: waymark-cli experiment).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "engine/core/random.h"
#include "engine/core/units.h"
#include "engine/sim/scenario.h"
#include "tests/experiments/clutter_experiment.h"
#include "tests/experiments/marker_accuracy_experiment.h"
#include "tests/experiments/marker_kits.h"
#include "tests/experiments/marker_plate.h"
#include "tests/experiments/rendered_calibration.h"

namespace waymark::experiments {
namespace {

// A detector that finds nothing, with the placeholder square marker's layout: enough for the
// plate geometry tests, which do not detect.
class NoDetector final : public markers::MarkerDetector {
 public:
  markers::MarkerType type() const override { return markers::MarkerType::kArtmBinocular; }
  markers::MarkerLayout Layout(int id) const override {
    markers::MarkerLayout layout;
    layout.type = type();
    layout.id = id;
    layout.size_m = 0.06;
    return layout;
  }
  markers::ImageDetections Detect(const Image8&, const CameraModel&) const override { return {}; }
};

MarkerKit SquareKit() {
  MarkerKit kit;
  kit.type = markers::MarkerType::kArtmBinocular;
  kit.detector = std::make_shared<NoDetector>();
  kit.make_marker = [](int id) { return pattern::MakeSquareMarker(id, 60.0, 0.0, 0); };
  kit.plate_ids = {1, 2, 3, 4};
  return kit;
}

sim::Scenario SmallScenario() {
  sim::Scenario s = sim::DefaultScenario();
  sim::SetResolution(s, 640, 512);
  return s;
}

// One rendered calibration for every end-to-end test of this binary (1280 x 1024, 12 views: a
// third flat, the rest tilted), made once.
constexpr int kTestWidth = 1280;
constexpr int kTestHeight = 1024;

sim::Scenario TestScenario() {
  sim::Scenario s = sim::DefaultScenario();
  sim::SetResolution(s, kTestWidth, kTestHeight);
  return s;
}

const RenderedCalibration& TestCalibration() {
  static const RenderedCalibration calibration = [] {
    RenderedCalibrationOptions options;
    options.views = 12;
    return CalibrateRigFromRenders(TestScenario(), options);
  }();
  return calibration;
}

bool Mentions(const std::vector<std::string>& problems, const std::string& field) {
  for (const auto& p : problems) {
    if (p.rfind(field + ":", 0) == 0) return true;
  }
  return false;
}

TEST(MarkerPlate, FourMarkersAt170mmWithinThePrintTolerance) {
  const MarkerPlate plate = MakeMarkerPlate(SquareKit(), MarkerPlateOptions{}, 3);
  ASSERT_EQ(plate.true_plate_from_marker.size(), 4u);
  EXPECT_DOUBLE_EQ(plate.marker_size_m, 0.06);
  double max_error_mm = 0.0;
  for (const auto& pair : kPlatePairs) {
    const auto i = static_cast<std::size_t>(pair[0]);
    const auto j = static_cast<std::size_t>(pair[1]);
    const double nominal = MmFromM((plate.nominal_plate_from_marker[i].translation() -
                                    plate.nominal_plate_from_marker[j].translation())
                                       .norm());
    const double truth = MmFromM((plate.true_plate_from_marker[i].translation() -
                                  plate.true_plate_from_marker[j].translation())
                                     .norm());
    EXPECT_NEAR(nominal, 170.0, 1e-9);
    EXPECT_LE(std::abs(truth - nominal), 0.1 + 1e-12);
    max_error_mm = std::max(max_error_mm, std::abs(truth - nominal));
  }
  EXPECT_GT(max_error_mm, 0.001);  // the print error is really applied
  // The printed pattern carries the marker where the truth says: the dark outer square of
  // marker 0 covers its true centre offset by 0.9 half-sides, the light surround does not.
  const Eigen::Vector2d c = plate.true_plate_from_marker[0].translation().head<2>();
  EXPECT_LT(*plate.pattern.Reflectance(c + Eigen::Vector2d(0.0299, 0.0)), 0.2);
  EXPECT_GT(*plate.pattern.Reflectance(c + Eigen::Vector2d(0.0302, 0.0)), 0.5);
}

TEST(MarkerPlate, RejectsAKitWithoutFourIds) {
  MarkerKit kit = SquareKit();
  kit.plate_ids = {1, 2, 3};
  try {
    MakeMarkerPlate(kit, MarkerPlateOptions{}, 1);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("4 marker ids"), std::string::npos) << e.what();
  }
}

TEST(PlateBench, CentredPlateIsInViewAtTheDetectionHeight) {
  PlateBench bench(SmallScenario(), MakeMarkerPlate(SquareKit(), MarkerPlateOptions{}, 1), 0.45);
  const Pose centred = bench.WorldFromPlate(0.0, 0.0, 0.0);
  EXPECT_TRUE(bench.MarkersInView(centred, {0, 1, 2, 3}, 10.0, true));
  EXPECT_FALSE(bench.MarkersInView(bench.WorldFromPlate(0.5, 0.0, 0.0), {0}, 10.0, false));
  bench.SetPlatePose(centred);
  for (int k = 0; k < 4; ++k) {
    const Pose camera_from_marker = bench.TrueCameraFromMarker(k);
    EXPECT_NEAR(camera_from_marker.translation().z(), 0.45, 1e-9);
    // The marker faces the camera: its z axis points back along the optical axis.
    EXPECT_NEAR(camera_from_marker.rotation().col(2).z(), -1.0, 1e-9);
  }
  bench.Render();
  const FramePair a = bench.Expose(1);
  const FramePair b = bench.Expose(2);
  ASSERT_EQ(a.left.width, 640);
  EXPECT_NE(a.left.pixels, b.left.pixels);                // a new noise draw per grab
  EXPECT_EQ(a.left.pixels, bench.Expose(1).left.pixels);  // deterministic
}

TEST(MarkerAccuracyOptions, ValidateNamesEveryBadField) {
  MarkerAccuracyOptions o;
  EXPECT_TRUE(o.Validate().empty());
  o.static_detections = 1;
  o.placements = 0;
  o.heights_mm = {100.0};
  o.max_yaw_deg = -1.0;
  o.plate.spacing_mm = 0.0;
  o.calibration.views = 3;
  o.calibration.max_tilt_deg = 0.0;
  const auto problems = o.Validate();
  for (const char* field : {"static_detections", "placements", "heights_mm", "max_yaw_deg",
                            "plate.spacing_mm", "calibration.views", "calibration.max_tilt_deg"}) {
    EXPECT_TRUE(Mentions(problems, field)) << field;
  }
  EXPECT_THROW(RunMarkerAccuracy(SmallScenario(), SquareKit(), o), std::invalid_argument);
  // Nothing is calibrated with the true rig alone, so the calibration options do not matter.
  MarkerAccuracyOptions truth_only;
  truth_only.rigs = RigChoice::kTrue;
  truth_only.calibration.views = 3;
  EXPECT_TRUE(truth_only.Validate().empty());
}

TEST(MarkerAccuracyOptions, RigChoiceParsesOnlyTheThreeNames) {
  EXPECT_EQ(ParseRigChoice("estimated"), RigChoice::kEstimated);
  EXPECT_EQ(ParseRigChoice("true"), RigChoice::kTrue);
  EXPECT_EQ(ParseRigChoice("both"), RigChoice::kBoth);
  EXPECT_FALSE(ParseRigChoice("truth").has_value());
  EXPECT_FALSE(ParseRigChoice("").has_value());
  EXPECT_EQ(RigSourceLabel(RigSource::kTrue), "true rig (reference, not reachable in practice)");
}

TEST(MarkerAccuracy, AnEstimatedRigNeedsACalibrationOfTheSameScenario) {
  MarkerAccuracyOptions o;
  o.static_detections = 2;
  o.placements = 3;
  o.heights_mm = {450.0};
  // No calibration for an estimated rig: a programming error.
  EXPECT_THROW(RunMarkerAccuracyWithCalibration(SmallScenario(), SquareKit(), o, nullptr),
               std::invalid_argument);
  // A calibration of another resolution.
  EXPECT_THROW(
      RunMarkerAccuracyWithCalibration(SmallScenario(), SquareKit(), o, &TestCalibration()),
      std::invalid_argument);
}

TEST(RenderedCalibrationOptions, ValidateNamesEveryBadField) {
  RenderedCalibrationOptions o;
  EXPECT_TRUE(o.Validate().empty());
  o.views = 5;
  o.max_tilt_deg = 61.0;
  o.perspective_iterations = -1;
  const auto problems = o.Validate();
  for (const char* field : {"views", "max_tilt_deg", "perspective_iterations"}) {
    EXPECT_TRUE(Mentions(problems, field)) << field;
  }
  EXPECT_THROW(CalibrateRigFromRenders(TestScenario(), o), std::invalid_argument);
}

TEST(RenderedCalibration, JsonRoundTripKeepsTheRigs) {
  const RenderedCalibration& c = TestCalibration();
  const RenderedCalibration back = RenderedCalibrationFromJson(RenderedCalibrationJson(c));
  EXPECT_EQ(back.options.views, c.options.views);
  EXPECT_EQ(back.views_used, c.views_used);
  EXPECT_EQ(back.rms_px, c.rms_px);
  EXPECT_EQ(back.extrinsic_std, c.extrinsic_std);
  EXPECT_EQ(back.rig.left().Parameters(), c.rig.left().Parameters());
  EXPECT_EQ(back.true_rig.right().Parameters(), c.true_rig.right().Parameters());
  EXPECT_TRUE(back.rig.right_from_left().IsApprox(c.rig.right_from_left(), 1e-15, 1e-12));
  // An experiment output holding it under "calibration" reads too; a broken one names the field.
  EXPECT_EQ(
      RenderedCalibrationFromJson("{\"calibration\": " + RenderedCalibrationJson(c) + "}").rms_px,
      c.rms_px);
  try {
    RenderedCalibrationFromJson("{\"calibration\": {\"views_requested\": 60}}");
    FAIL() << "expected BadInput";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("calibration.max_tilt_deg: missing"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(RenderedCalibrationFromJson("{\"calibration\": null}"), std::invalid_argument);
  EXPECT_THROW(RenderedCalibrationFromJson("not json"), std::invalid_argument);
}

// The estimated rig comes from the renders: close to the truth, within the uncertainty the
// solver reports (3 sigma of the norm), but not equal to it.
TEST(RenderedCalibration, EstimatesTheRigWithinItsReportedUncertainty) {
  const RenderedCalibration& c = TestCalibration();
  EXPECT_EQ(c.views_rendered, 12);
  EXPECT_GE(c.views_used, 10);
  EXPECT_GT(c.rms_px, 0.0);
  EXPECT_LT(c.rms_px, 0.5);
  EXPECT_GT(c.rectification_error_px, 0.0);
  ASSERT_EQ(c.extrinsic_std.size(), 6u);
  ASSERT_EQ(c.left_parameter_std.size(), 10u);
  ASSERT_EQ(c.right_parameter_std.size(), 10u);
  const double sigma_t_mm =
      MmFromM(Eigen::Vector3d(c.extrinsic_std[3], c.extrinsic_std[4], c.extrinsic_std[5]).norm());
  const double sigma_r_deg = DegFromRad(
      Eigen::Vector3d(c.extrinsic_std[0], c.extrinsic_std[1], c.extrinsic_std[2]).norm());
  EXPECT_GT(sigma_t_mm, 0.0);
  EXPECT_GT(c.right_from_left_translation_error_mm, 0.0);  // estimated, not copied
  EXPECT_LT(c.right_from_left_translation_error_mm, 3.0 * sigma_t_mm);
  EXPECT_GT(c.right_from_left_rotation_error_deg, 0.0);
  // The rotation vector's sigma and the rotation angle of the error agree to first order (the
  // vector is 0.24 rad long; its Jacobian differs from identity by < 15 %).
  EXPECT_LT(c.right_from_left_rotation_error_deg, 1.15 * 3.0 * sigma_r_deg);
  EXPECT_NE(c.fx_left_error_px, 0.0);
  EXPECT_LT(std::abs(c.fx_left_error_px), 3.0 * c.left_parameter_std[0]);
  EXPECT_LT(std::abs(c.fx_right_error_px), 3.0 * c.right_parameter_std[0]);
  // One perturbed rig per calibrated parameter (skew is fixed).
  const auto perturbed = PerturbedRigs(c);
  EXPECT_EQ(perturbed.size(), 9u + 9u + 6u);
  for (const auto& p : perturbed) {
    const bool left = p.parameter.rfind("left.", 0) == 0;
    const bool extrinsic = p.parameter.rfind("right_from_left.", 0) == 0;
    EXPECT_TRUE(left || extrinsic || p.parameter.rfind("right.", 0) == 0) << p.parameter;
    const bool changed = !(p.rig.left().Parameters() == c.rig.left().Parameters() &&
                           p.rig.right().Parameters() == c.rig.right().Parameters() &&
                           p.rig.right_from_left().IsApprox(c.rig.right_from_left(), 1e-15, 1e-15));
    EXPECT_TRUE(changed) << p.parameter;
  }
}

TEST(ClutterOptions, ValidateNamesEveryBadField) {
  ClutterOptions o;
  EXPECT_TRUE(o.Validate().empty());
  o.scenes = 0;
  o.width_px = 10;
  o.shapes_per_scene = 0;
  const auto problems = o.Validate();
  for (const char* field : {"scenes", "width_px/height_px", "shapes_per_scene"}) {
    EXPECT_TRUE(Mentions(problems, field)) << field;
  }
}

TEST(Clutter, PatternsAreDeterministicAndVaried) {
  const auto a = MakeClutterPattern(5, 60, 0.5);
  const auto b = MakeClutterPattern(5, 60, 0.5);
  const auto c = MakeClutterPattern(6, 60, 0.5);
  EXPECT_GE(a.shapes().size(), 60u);
  EXPECT_EQ(a.shapes().size(), b.shapes().size());
  int differ = 0, dark = 0;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector2d p(-0.24 + 0.0024 * i, 0.1 - 0.001 * i);
    const double ra = *a.Reflectance(p);
    EXPECT_EQ(ra, *b.Reflectance(p));
    differ += ra != *c.Reflectance(p) ? 1 : 0;
    dark += ra < 0.3 ? 1 : 0;
  }
  EXPECT_GT(differ, 20);
  EXPECT_GT(dark, 5);
}

// End to end, tiny (1280 x 1024, 4 grabs, 4 placements at 450 mm), for every detector in the
// build. Bounds: at this size f = 1250 px and B = 114 mm, so one pixel of disparity is 1.4 mm of
// depth at 450 mm; corner/centre noise of a few hundredths to a tenth of a pixel keeps stereo
// poses within ~0.5 mm, so 1.5 mm (binocular) flags a real failure; ARTM-M's depth comes from
// the apparent size (a 0.1 px error on a 166 px side is 0.27 mm, more with the print error).
class MarkerAccuracyTest : public ::testing::TestWithParam<markers::MarkerType> {};

// The rows are measured with the rig calibrated from renders (end to end); the bounds are far
// above the calibration's share (about 0.1 mm here, see the next test).
TEST_P(MarkerAccuracyTest, MeasuresThePlate) {
  const markers::MarkerType type = GetParam();
  const sim::Scenario scenario = TestScenario();
  MarkerAccuracyOptions options;
  options.static_detections = 4;
  options.placements = 4;
  options.heights_mm = {450.0};
  options.rigs = RigChoice::kEstimated;
  SCOPED_TRACE(std::string(markers::MarkerTypeName(type)));
  const MarkerKit kit = *MakeMarkerKit(type, kTestWidth);
  const MarkerAccuracyResult r =
      RunMarkerAccuracyWithCalibration(scenario, kit, options, &TestCalibration());
  // Both frame constructions, estimated rig only (the true-rig rows: next test).
  ASSERT_EQ(r.methods.size(), kit.binocular ? 2u : 1u);
  for (const MethodResult& m : r.methods) EXPECT_EQ(m.rig_source, RigSource::kEstimated);
  ASSERT_TRUE(r.calibration.has_value());
  const HeightResult& h = r.methods.front().heights.front();
  // Detection rates are the detectors' own tests' business (the experiment reports them);
  // here the plate must be seen often enough to measure it.
  EXPECT_EQ(h.expected_static, 16);
  EXPECT_GE(h.detected_static, 8);
  EXPECT_EQ(h.placements, 4);
  EXPECT_TRUE(h.all_four_required);
  EXPECT_EQ(h.expected_placement_markers, 16);
  EXPECT_GE(h.detected_placement_markers, 8);
  EXPECT_LT(h.true_plane_rms_mm, 1e-6);  // the truth lies in the table plane
  const double bound_mm = kit.binocular ? 1.5 : 6.0;
  EXPECT_LT(h.static_truth.max_translation_mm, bound_mm);
  EXPECT_LT(h.placement_truth.max_translation_mm, bound_mm);
  EXPECT_LT(h.placement_truth.max_rotation_deg, kit.binocular ? 1.0 : 3.0);
  ASSERT_FALSE(h.distances.empty());
  for (const auto& d : h.distances) {
    EXPECT_NEAR(d.as_printed_mm, 170.0, 0.1 + 1e-9);
    EXPECT_NEAR(d.measured_mm.mean, d.as_printed_mm, kit.binocular ? 1.0 : 6.0) << d.pair;
  }
  // Static grabs differ only by sensor noise: the spread is far below the pose error bound.
  EXPECT_LT(h.repeatability.tol[2], bound_mm);
  const ExperimentReport report = FormatMarkerAccuracy(r, options);
  EXPECT_NE(report.json.find("\"thesis\""), std::string::npos);
  EXPECT_NE(report.json.find("\"rms_px\""), std::string::npos);
  EXPECT_NE(report.markdown.find("tol_w (Table 55)"), std::string::npos);
  EXPECT_NE(report.markdown.find("calibrated from 12 rendered plate views"), std::string::npos);
  EXPECT_EQ(report.markdown.find("true rig (reference"), std::string::npos);
}

// The estimated-rig path really measures with the rig calibrated from renders, and its results
// differ from the true rig's on the same images by no more than the calibration's uncertainty
// allows: for a quantity q, 3 sum_i |q(rig + sigma_i e_i) - q(rig)| over the calibrated
// parameters (PerturbedRigs; a bound on 3 sigma whatever the correlations), evaluated by
// triangulating the true marker centres projected with the estimated rig.
TEST(MarkerAccuracy, EstimatedRigAgreesWithTheTrueRigWithinTheCalibrationUncertainty) {
  const auto types = AvailableMarkerTypes();
  const bool has_fpm =
      std::find(types.begin(), types.end(), markers::MarkerType::kFpm) != types.end();
  if (!has_fpm) GTEST_SKIP() << "the FPM detector is not part of this build";
  const RenderedCalibration& c = TestCalibration();
  const sim::Scenario scenario = TestScenario();
  const MarkerKit kit = *MakeMarkerKit(markers::MarkerType::kFpm, kTestWidth);
  MarkerAccuracyOptions options;
  options.static_detections = 3;
  options.placements = 3;
  options.heights_mm = {450.0};
  const MarkerAccuracyResult r = RunMarkerAccuracyWithCalibration(scenario, kit, options, &c);
  ASSERT_EQ(r.methods.size(), 4u);  // estimated, true x rigid-fit, thesis-frame
  const MethodResult& estimated = r.methods[0];
  const MethodResult& truth = r.methods[2];
  ASSERT_EQ(estimated.rig_source, RigSource::kEstimated);
  ASSERT_EQ(truth.rig_source, RigSource::kTrue);
  ASSERT_EQ(estimated.method, truth.method);
  // The rig used: the calibration's estimate, a small non-zero distance from the truth.
  EXPECT_EQ(estimated.rig.left().Parameters(), c.rig.left().Parameters());
  EXPECT_TRUE(estimated.rig.right_from_left().IsApprox(c.rig.right_from_left(), 1e-15, 1e-15));
  EXPECT_EQ(truth.rig.left().Parameters(), c.true_rig.left().Parameters());
  const double baseline_difference_mm =
      std::abs(MmFromM(estimated.rig.BaselineM() - truth.rig.BaselineM()));
  EXPECT_GT(baseline_difference_mm, 0.0);
  EXPECT_LT(baseline_difference_mm, 0.5);
  ASSERT_TRUE(r.calibration.has_value());
  EXPECT_GT(r.calibration->rms_px, 0.0);
  const ExperimentReport report = FormatMarkerAccuracy(r, options);
  EXPECT_NE(report.markdown.find("true rig (reference, not reachable in practice)"),
            std::string::npos);
  EXPECT_NE(report.json.find("\"rig\": \"estimated\""), std::string::npos);
  EXPECT_NE(report.json.find("\"rig\": \"true\""), std::string::npos);

  // Calibration sensitivity at the true marker centres of a plate pose: the centres as the
  // estimated rig triangulates them, and as each perturbed rig does from the same pixels.
  const MarkerPlate plate =
      MakeMarkerPlate(kit, options.plate, MixSeed(options.seed, HashName("marker_plate")));
  PlateBench bench(scenario, plate, 0.45);
  const auto perturbed = PerturbedRigs(c);
  struct Sensitivity {
    std::vector<Eigen::Vector3d> centre;                // per marker
    std::vector<std::vector<Eigen::Vector3d>> shifted;  // per marker, per perturbed rig
  };
  const auto sensitivity = [&](const Pose& world_from_plate) {
    bench.SetPlatePose(world_from_plate);
    Sensitivity out;
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d p = bench.TrueCameraFromMarker(k).translation();
      const auto ul = c.rig.left().Project(p);
      const auto ur = c.rig.right().Project(c.rig.right_from_left().WithFrames({}, {}) * p);
      EXPECT_TRUE(ul && ur);
      if (!ul || !ur) return out;
      const auto base = c.rig.Triangulate(*ul, *ur);
      EXPECT_TRUE(base);
      if (!base) return out;
      out.centre.push_back(base->p_in_left);
      out.shifted.emplace_back();
      for (const auto& rig : perturbed) {
        const auto t = rig.rig.Triangulate(*ul, *ur);
        EXPECT_TRUE(t) << rig.parameter;
        out.shifted.back().push_back(t ? t->p_in_left : base->p_in_left);
      }
    }
    return out;
  };
  const Sensitivity at_static = sensitivity(bench.WorldFromPlate(0.0, 0.0, 0.0));
  ASSERT_EQ(at_static.centre.size(), 4u);
  const std::vector<Eigen::Vector3d>& centre = at_static.centre;
  const std::vector<std::vector<Eigen::Vector3d>>& shifted = at_static.shifted;
  // Mean pose of each marker over the static grabs, each rig: the same images.
  const HeightResult& he = estimated.heights.front();
  const HeightResult& ht = truth.heights.front();
  ASSERT_EQ(he.detected_static, ht.detected_static);
  ASSERT_GE(he.detected_static, 8);
  const double bias_difference_mm =
      (Eigen::Vector3d(he.static_truth.mean_xyz_mm[0], he.static_truth.mean_xyz_mm[1],
                       he.static_truth.mean_xyz_mm[2]) -
       Eigen::Vector3d(ht.static_truth.mean_xyz_mm[0], ht.static_truth.mean_xyz_mm[1],
                       ht.static_truth.mean_xyz_mm[2]))
          .norm();
  double position_bound_mm = 0.0;  // 3 sigma bound of the mean marker position's shift
  for (std::size_t i = 0; i < perturbed.size(); ++i) {
    Eigen::Vector3d mean_shift = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < 4; ++k) mean_shift += (shifted[k][i] - centre[k]) / 4.0;
    position_bound_mm += 3.0 * MmFromM(mean_shift.norm());
  }
  EXPECT_GT(bias_difference_mm, 1e-6);  // the rigs really differ in the result
  EXPECT_LT(bias_difference_mm, position_bound_mm)
      << "estimated-rig mean position differs from the true rig's by more than 3 sigma of the "
         "calibration";
  // Distances over the placements: each pair's mean, estimated vs true rig, against the largest
  // bound of that distance over plate positions across the overlap (the placements' area).
  std::vector<double> distance_bound_mm(kPlatePairs.size(), 0.0);
  for (const double x : {-0.06, 0.0, 0.06}) {
    for (const double y : {-0.04, 0.0, 0.04}) {
      for (const double yaw : {-0.5, 0.0, 0.5}) {
        const Pose pose = bench.WorldFromPlate(x, y, yaw);
        if (!bench.MarkersInView(pose, {0, 1, 2, 3}, 0.0, true)) continue;
        const Sensitivity s = sensitivity(pose);
        if (s.centre.size() != 4) continue;
        for (std::size_t q = 0; q < kPlatePairs.size(); ++q) {
          const auto i = static_cast<std::size_t>(kPlatePairs[q][0]);
          const auto j = static_cast<std::size_t>(kPlatePairs[q][1]);
          const double d0 = (s.centre[i] - s.centre[j]).norm();
          double bound_mm = 0.0;
          for (std::size_t p = 0; p < perturbed.size(); ++p) {
            bound_mm += 3.0 * MmFromM(std::abs((s.shifted[i][p] - s.shifted[j][p]).norm() - d0));
          }
          distance_bound_mm[q] = std::max(distance_bound_mm[q], bound_mm);
        }
      }
    }
  }
  ASSERT_EQ(he.distances.size(), ht.distances.size());
  for (std::size_t q = 0; q < he.distances.size(); ++q) {
    const double difference_mm =
        std::abs(he.distances[q].measured_mm.mean - ht.distances[q].measured_mm.mean);
    EXPECT_GT(distance_bound_mm[q], 0.0);
    EXPECT_LT(difference_mm, distance_bound_mm[q]) << he.distances[q].pair;
  }
}

INSTANTIATE_TEST_SUITE_P(AvailableDetectors, MarkerAccuracyTest,
                         ::testing::ValuesIn(AvailableMarkerTypes()),
                         [](const ::testing::TestParamInfo<markers::MarkerType>& param_info) {
                           std::string name(markers::MarkerTypeName(param_info.param));
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name;
                         });
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(MarkerAccuracyTest);

// No false detection (issue 5): 50 marker-free clutter scenes at 480 x 384 (the CLI experiment
// runs 1,000); every detector in the build must report zero markers.
TEST(Clutter, NoDetectorReportsAMarkerInClutter) {
  const auto types = AvailableMarkerTypes();
  if (types.empty()) GTEST_SKIP() << "no marker detector in this build";
  std::vector<MarkerKit> kits;
  for (const auto t : types) kits.push_back(*MakeMarkerKit(t, 480));
  std::vector<const MarkerKit*> pointers;
  for (const auto& k : kits) pointers.push_back(&k);
  ClutterOptions options;
  options.scenes = 50;
  options.width_px = 480;
  options.height_px = 384;
  const ClutterResult r = RunClutterExperiment(sim::DefaultScenario(), pointers, options);
  long long rejected = 0;
  for (const auto& d : r.detectors) {
    SCOPED_TRACE(std::string(markers::MarkerTypeName(d.type)));
    EXPECT_EQ(d.images, 50);
    EXPECT_EQ(d.false_markers, 0) << (d.examples.empty() ? "" : d.examples.front());
    rejected += d.rejected_candidates;
  }
  EXPECT_GT(rejected, 0);  // the clutter did reach the detectors' checks
}

}  // namespace
}  // namespace waymark::experiments

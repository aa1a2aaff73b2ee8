// SPDX-License-Identifier: GPL-3.0-or-later
// Tests of the marker experiments' machinery (measurement plate, bench, clutter, options) and
// small end-to-end runs with every detector in the build (full-size runs: waymark-cli experiment).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "engine/core/units.h"
#include "engine/sim/scenario.h"
#include "tests/experiments/clutter_experiment.h"
#include "tests/experiments/marker_accuracy_experiment.h"
#include "tests/experiments/marker_kits.h"
#include "tests/experiments/marker_plate.h"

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
                                    plate.nominal_plate_from_marker[j].translation()).norm());
    const double truth = MmFromM((plate.true_plate_from_marker[i].translation() -
                                  plate.true_plate_from_marker[j].translation()).norm());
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
  EXPECT_NE(a.left.pixels, b.left.pixels);  // a new noise draw per grab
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
  const auto problems = o.Validate();
  for (const char* field : {"static_detections", "placements", "heights_mm", "max_yaw_deg",
                            "plate.spacing_mm"}) {
    EXPECT_TRUE(Mentions(problems, field)) << field;
  }
  EXPECT_THROW(RunMarkerAccuracy(SmallScenario(), SquareKit(), o), std::invalid_argument);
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

TEST_P(MarkerAccuracyTest, MeasuresThePlate) {
  const markers::MarkerType type = GetParam();
  sim::Scenario scenario = sim::DefaultScenario();
  sim::SetResolution(scenario, 1280, 1024);
  MarkerAccuracyOptions options;
  options.static_detections = 4;
  options.placements = 4;
  options.heights_mm = {450.0};
  SCOPED_TRACE(std::string(markers::MarkerTypeName(type)));
  const MarkerKit kit = *MakeMarkerKit(type, 1280);
  const MarkerAccuracyResult r = RunMarkerAccuracy(scenario, kit, options);
  ASSERT_FALSE(r.methods.empty());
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
  EXPECT_NE(report.markdown.find("tol_w (Table 55)"), std::string::npos);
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

// SPDX-License-Identifier: GPL-3.0-or-later
// Stereo and monocular marker poses on synthetic projected points (no rendering): a fake
// detector returns the exact projections of a known marker, optionally with Gaussian noise, and
// the poses are compared with the ground truth.
#include "engine/markers/stereo_pose.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "engine/core/random.h"
#include "engine/core/units.h"

namespace waymark::markers {
namespace {

// Returns preset detections: the left ones for an image filled with 1, the right ones for 2.
class FakeDetector : public MarkerDetector {
 public:
  explicit FakeDetector(MarkerLayout layout) : layout_(std::move(layout)) {}
  MarkerType type() const override { return layout_.type; }
  MarkerLayout Layout(int id) const override {
    MarkerLayout l = layout_;
    l.id = id;
    return l;
  }
  ImageDetections Detect(const Image8& image, const CameraModel&) const override {
    const auto it = by_fill_.find(image.pixels.empty() ? 0 : image.pixels[0]);
    return it == by_fill_.end() ? ImageDetections{} : it->second;
  }
  std::map<int, ImageDetections> by_fill_;

 private:
  MarkerLayout layout_;
};

MarkerLayout SquareLayout(double size_m, bool with_centre) {
  MarkerLayout l;
  l.type = MarkerType::kArtmBinocular;
  l.size_m = size_m;
  const double h = size_m / 2.0;
  l.points = {
      {"corner_0", {-h, -h}}, {"corner_1", {h, -h}}, {"corner_2", {h, h}}, {"corner_3", {-h, h}}};
  if (with_centre) l.points.push_back({"centre", {0.0, 0.0}});
  return l;
}

StereoRig MakeRig() {
  const CameraModel left(640, 512, {800.0, 800.0, 320.0, 256.0, 0.0},
                         {-0.1, 0.05, 0.0, 1e-4, -1e-4});
  const CameraModel right(640, 512, {805.0, 803.0, 318.0, 259.0, 0.0},
                          {-0.09, 0.04, 0.0, 0.0, 1e-4});
  // Right camera 120 mm to the right of the left one, verged 8 degrees towards it.
  Vector6d p;
  p << -120.0, 0.5, 1.0, 0.3, -8.0, 0.2;
  return StereoRig(left, right, Pose::FromXyzMmEulerDeg(p));
}

Pose TrueMarker(int variant) {
  Vector6d p;
  p << 20.0 + 5 * variant, -15.0, 450.0, 170.0 + variant, 12.0 - variant, 30.0 + 7 * variant;
  return Pose::FromXyzMmEulerDeg(p, Frame::Camera(), Frame::Marker(5));
}

Detection2d Project(const MarkerLayout& layout, const CameraModel& camera,
                    const Pose& camera_from_x, const Pose& camera_from_marker, double sigma_px,
                    Random& random) {
  Detection2d d;
  d.type = layout.type;
  d.id = layout.id;
  for (const LayoutPoint& p : layout.points) {
    const Eigen::Vector3d x =
        camera_from_x *
        (camera_from_marker * Eigen::Vector3d(p.position_m.x(), p.position_m.y(), 0.0));
    Eigen::Vector2d px = *camera.Project(x);
    px += sigma_px * Eigen::Vector2d(random.Normal(), random.Normal());
    d.points_px.push_back(px);
    d.outline_px.push_back(px);
  }
  d.confidence = 1.0;
  return d;
}

struct StereoCase {
  FakeDetector detector;
  FramePair frames;
};

StereoCase MakeCase(const MarkerLayout& layout, const StereoRig& rig, const Pose& truth,
                    double sigma_px, std::uint64_t seed) {
  Random random(seed);
  StereoCase c{FakeDetector(layout), {}};
  MarkerLayout l = layout;
  l.id = 5;
  c.detector.by_fill_[1].markers.push_back(Project(l, rig.left(), Pose(), truth, sigma_px, random));
  c.detector.by_fill_[2].markers.push_back(
      Project(l, rig.right(), rig.right_from_left(), truth, sigma_px, random));
  c.frames.left = Image8(4, 4, 1);
  c.frames.right = Image8(4, 4, 2);
  return c;
}

TEST(StereoPoseTest, NoiselessPointsGiveTheTruePoseWithBothFrameMethods) {
  const StereoRig rig = MakeRig();
  const MarkerLayout layout = SquareLayout(0.06, false);
  for (int variant = 0; variant < 3; ++variant) {
    const Pose truth = TrueMarker(variant);
    StereoCase c = MakeCase(layout, rig, truth, 0.0, 1);
    for (const FrameMethod method : {FrameMethod::kRigidFit, FrameMethod::kThesisFrame}) {
      StereoPoseOptions options;
      options.method = method;
      const StereoDetections d = DetectStereo(c.detector, c.frames, rig, options);
      ASSERT_EQ(d.markers.size(), 1u);
      EXPECT_TRUE(d.rejected.empty());
      const MarkerPose3d& m = d.markers[0];
      EXPECT_EQ(m.id, 5);
      EXPECT_EQ(m.camera_from_marker.target(), Frame::Camera());
      EXPECT_EQ(m.camera_from_marker.source(), Frame::Marker(5));
      const PoseDifference e = Difference(truth, m.camera_from_marker);
      EXPECT_LT(e.translation_m, 1e-7);
      EXPECT_LT(e.rotation_rad, 1e-6);
      EXPECT_LT(m.fit_rms_m, 1e-7);
      for (std::size_t i = 0; i < 4; ++i) {
        ASSERT_TRUE(m.points_camera_m[i].has_value());
        EXPECT_LT(m.triangulation_rms_px[i], 1e-6);
        ASSERT_TRUE(m.fit_residual_m[i].has_value());
      }
    }
  }
}

// Statistical bound: with σ px per coordinate, the depth of each triangulated point is uncertain
// by about dz = z²/(f b) · σ·√2 (Eq. 42, disparity of two noisy points); the pose origin averages
// four points, so its error RMS is about dz/2 (depth dominates). The bound is 2x that.
TEST(StereoPoseTest, PositionErrorUnderNoiseFollowsTheDepthResolution) {
  const StereoRig rig = MakeRig();
  const MarkerLayout layout = SquareLayout(0.06, false);
  const double sigma = 0.2;
  const Pose truth = TrueMarker(1);
  const double dz = rig.DepthResolutionM(truth.translation().z(), sigma * std::sqrt(2.0));
  for (const FrameMethod method : {FrameMethod::kRigidFit, FrameMethod::kThesisFrame}) {
    double sum2 = 0.0;
    double sum2_rot = 0.0;
    const int trials = 60;
    for (int k = 0; k < trials; ++k) {
      StereoCase c = MakeCase(layout, rig, truth, sigma, 100 + static_cast<std::uint64_t>(k));
      StereoPoseOptions options;
      options.method = method;
      const StereoDetections d = DetectStereo(c.detector, c.frames, rig, options);
      ASSERT_EQ(d.markers.size(), 1u) << (d.rejected.empty() ? "" : d.rejected[0].reason);
      const PoseDifference e = Difference(truth, d.markers[0].camera_from_marker);
      sum2 += e.translation_m * e.translation_m;
      sum2_rot += e.rotation_rad * e.rotation_rad;
    }
    const double rms = std::sqrt(sum2 / trials);
    const double rms_rot = std::sqrt(sum2_rot / trials);
    // Rotation: depth errors dz on points 60 mm apart tilt the axes by about dz / 60 mm.
    EXPECT_LT(rms, 2.0 * dz / 2.0) << "method " << static_cast<int>(method);
    EXPECT_GT(rms, 0.1 * dz / 2.0) << "noise must show";
    EXPECT_LT(rms_rot, 2.0 * dz / 0.06);
  }
}

TEST(StereoPoseTest, PointOffItsEpipolarLineIsDroppedAndNamed) {
  const StereoRig rig = MakeRig();
  const MarkerLayout layout = SquareLayout(0.06, true);
  const Pose truth = TrueMarker(0);
  StereoCase c = MakeCase(layout, rig, truth, 0.0, 1);
  // Corner 2 moved 6 px across the epipolar direction (nearly vertical for this rig).
  *c.detector.by_fill_[2].markers[0].points_px[2] += Eigen::Vector2d(0.0, 6.0);
  StereoPoseOptions options;
  const StereoDetections fit = DetectStereo(c.detector, c.frames, rig, options);
  ASSERT_EQ(fit.markers.size(), 1u);
  EXPECT_FALSE(fit.markers[0].points_camera_m[2].has_value());
  EXPECT_LT(Difference(truth, fit.markers[0].camera_from_marker).translation_m, 1e-7);
  // The thesis frame needs all four corners.
  options.method = FrameMethod::kThesisFrame;
  const StereoDetections thesis = DetectStereo(c.detector, c.frames, rig, options);
  EXPECT_TRUE(thesis.markers.empty());
  ASSERT_EQ(thesis.rejected.size(), 1u);
  EXPECT_NE(thesis.rejected[0].reason.find("corner_2 missing"), std::string::npos)
      << thesis.rejected[0].reason;
  EXPECT_NE(thesis.rejected[0].reason.find("epipolar"), std::string::npos);
}

TEST(StereoPoseTest, InconsistentDepthIsRejectedByTheFitRms) {
  const StereoRig rig = MakeRig();
  const MarkerLayout layout = SquareLayout(0.06, false);
  StereoCase c = MakeCase(layout, rig, TrueMarker(0), 0.0, 1);
  // Along the epipolar line (horizontal): passes the gate, but puts corner 1 ~20 mm deeper.
  *c.detector.by_fill_[2].markers[0].points_px[1] += Eigen::Vector2d(-10.0, 0.0);
  StereoPoseOptions options;
  options.max_epipolar_px = 3.0;
  const StereoDetections d = DetectStereo(c.detector, c.frames, rig, options);
  EXPECT_TRUE(d.markers.empty());
  ASSERT_EQ(d.rejected.size(), 1u);
  EXPECT_NE(d.rejected[0].reason.find("fit RMS"), std::string::npos) << d.rejected[0].reason;
}

TEST(StereoPoseTest, MarkerSeenInOneImageOnlyIsRejectedWithTheSide) {
  const StereoRig rig = MakeRig();
  const MarkerLayout layout = SquareLayout(0.06, false);
  StereoCase c = MakeCase(layout, rig, TrueMarker(0), 0.0, 1);
  c.detector.by_fill_[2].markers[0].id = 9;
  const StereoDetections d = DetectStereo(c.detector, c.frames, rig);
  EXPECT_TRUE(d.markers.empty());
  ASSERT_EQ(d.rejected.size(), 2u);
  EXPECT_EQ(d.rejected[0].reason, "id 5 seen only in the left image");
  EXPECT_EQ(d.rejected[1].reason, "id 9 seen only in the right image");
}

TEST(StereoPoseTest, OptionsValidateNamesEveryField) {
  StereoPoseOptions o;
  EXPECT_TRUE(o.Validate().empty());
  o.max_epipolar_px = 0.0;
  o.max_fit_rms_mm = -1.0;
  o.min_points = 2;
  o.method = FrameMethod::kPnp;
  const auto problems = o.Validate();
  ASSERT_EQ(problems.size(), 4u);
  EXPECT_NE(problems[0].find("max_epipolar_px"), std::string::npos);
  EXPECT_NE(problems[1].find("max_fit_rms_mm"), std::string::npos);
  EXPECT_NE(problems[2].find("min_points: must be >= 3, got 2"), std::string::npos);
  EXPECT_NE(problems[3].find("method"), std::string::npos);
  const StereoRig rig = MakeRig();
  StereoCase c = MakeCase(SquareLayout(0.06, false), rig, TrueMarker(0), 0.0, 1);
  EXPECT_THROW(DetectStereo(c.detector, c.frames, rig, o), std::invalid_argument);
  MonoPoseOptions m;
  m.max_reprojection_rms_px = 0.0;
  ASSERT_EQ(m.Validate().size(), 1u);
  EXPECT_NE(m.Validate()[0].find("max_reprojection_rms_px"), std::string::npos);
}

TEST(StereoPoseTest, ThesisFrameNeedsAnAxisRectangle) {
  MarkerLayout triangle;
  triangle.size_m = 0.06;
  triangle.points = {
      {"a", {0.0, 0.0}}, {"b", {0.03, 0.0}}, {"c", {0.0, 0.03}}, {"d", {0.01, 0.01}}};
  const std::vector<std::optional<Eigen::Vector3d>> pts = {
      Eigen::Vector3d(0, 0, 0.4), Eigen::Vector3d(0.03, 0, 0.4), Eigen::Vector3d(0, 0.03, 0.4),
      Eigen::Vector3d(0.01, 0.01, 0.4)};
  const MarkerFrameEstimate thesis = EstimateMarkerFrame(triangle, pts, FrameMethod::kThesisFrame);
  EXPECT_FALSE(thesis.camera_from_marker.has_value());
  EXPECT_NE(thesis.failure.find("rectangle"), std::string::npos);
  const MarkerFrameEstimate fit = EstimateMarkerFrame(triangle, pts, FrameMethod::kRigidFit);
  ASSERT_TRUE(fit.camera_from_marker.has_value());
  EXPECT_NEAR(fit.camera_from_marker->translation().z(), 0.4, 1e-12);
  EXPECT_THROW(EstimateMarkerFrame(triangle, {pts[0]}, FrameMethod::kRigidFit),
               std::invalid_argument);
}

TEST(MonoPoseTest, NoiselessCornersGiveTheTruePose) {
  const StereoRig rig = MakeRig();
  MarkerLayout layout = SquareLayout(0.06, false);
  layout.id = 5;
  Random random(1);
  for (int variant = 0; variant < 3; ++variant) {
    const Pose truth = TrueMarker(variant);
    const Detection2d d = Project(layout, rig.left(), Pose(), truth, 0.0, random);
    const auto pose = PoseFromImagePoints(layout, d.points_px, rig.left());
    ASSERT_TRUE(pose.has_value());
    const PoseDifference e = Difference(truth, pose->camera_from_marker);
    EXPECT_LT(e.translation_m, 1e-7);
    EXPECT_LT(e.rotation_rad, 1e-6);
    EXPECT_LT(pose->reprojection_rms_px, 1e-5);
    EXPECT_EQ(pose->method, FrameMethod::kPnp);
  }
}

// Monocular depth comes from the marker's apparent size: z = f s / w, so a side of w px measured
// with noise σ√2 gives dz ≈ z σ√2 / w per side; four sides average to about half of that.
TEST(MonoPoseTest, DepthErrorUnderNoiseFollowsTheApparentSize) {
  const StereoRig rig = MakeRig();
  MarkerLayout layout = SquareLayout(0.06, false);
  layout.id = 5;
  const Pose truth = TrueMarker(1);
  const double sigma = 0.2;
  const double z = truth.translation().z();
  const double side_px = rig.left().intrinsics().fx * 0.06 / z;
  const double dz = z * sigma * std::sqrt(2.0) / side_px;
  Random random(7);
  double sum2 = 0.0;
  const int trials = 60;
  FakeDetector detector(layout);
  for (int k = 0; k < trials; ++k) {
    detector.by_fill_[1].markers = {Project(layout, rig.left(), Pose(), truth, sigma, random)};
    const std::vector<MarkerPose3d> poses = DetectMono(detector, Image8(4, 4, 1), rig.left());
    ASSERT_EQ(poses.size(), 1u);
    const double e = poses[0].camera_from_marker.translation().z() - z;
    sum2 += e * e;
  }
  const double rms = std::sqrt(sum2 / trials);
  EXPECT_LT(rms, 2.0 * dz / 2.0);
  EXPECT_GT(rms, 0.1 * dz / 2.0);
}

TEST(MonoPoseTest, FewerThanFourPointsGiveNoPose) {
  const StereoRig rig = MakeRig();
  MarkerLayout layout = SquareLayout(0.06, false);
  Random random(1);
  Detection2d d = Project(layout, rig.left(), Pose(), TrueMarker(0), 0.0, random);
  d.points_px[3].reset();
  EXPECT_FALSE(PoseFromImagePoints(layout, d.points_px, rig.left()).has_value());
  d.points_px.pop_back();
  EXPECT_THROW(PoseFromImagePoints(layout, d.points_px, rig.left()), std::invalid_argument);
}

}  // namespace
}  // namespace waymark::markers

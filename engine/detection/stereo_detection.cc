// SPDX-License-Identifier: GPL-3.0-or-later
// The stereo methods of object detection (thesis 4.3.2–4.3.3 and the joint refinement beyond
// it) and their automatic outlier flags.
//
// Flag rules (ids stable; limits in FlagLimits):
//   left_right_disagreement  the SBM poses of the two images, both mapped into the left camera,
//                            disagree: their feature points do not triangulate consistently
//                            (RMS reprojection of the triangulated point, converted to mm at its
//                            depth, above max_left_right_mm), or their rotations differ by more
//                            than max_left_right_deg, or a mono depth differs from the
//                            triangulated depth by more than 10 x max_left_right_mm (mono depth
//                            is the weak direction of SBM; a wrong right image moves it by cm).
//   low_edge_support         the fraction of model contour samples with an image edge is below
//                            min_edge_support in an image (or in the joint refinement).
//   ellipse_residual         the RMS distance of the rim inliers from their fitted ellipse is
//                            above max_ellipse_residual_px in an image; or (joint) the refined
//                            pose puts the hole more than max_left_right_mm from the centre
//                            triangulated from both rim ellipses.
//   shadowed_chamfer         the hole's rim is not cleanly seen. ECT searches every rim on the
//                            feature's axis (both rings of a chamfer: which one shows depends on
//                            the light) and uses the one found on more of its circle; the flag
//                            is raised when that rim has edge points on less than
//                            min_rim_coverage of its visible samples in an image (a shadow or
//                            glare over part of the chamfer), or when its fitted semi-major axis
//                            is off the projected rim's by more than max(1 px, 5 %) (the other
//                            ring or a shadow edge was taken for the rim). ECT then keeps the
//                            SOT position.
//   high_residual            the refinement RMS is above max_residual_px (SBM per image, joint).

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>

#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/validation.h"
#include "engine/detection/stereo_geometry_impl.h"
#include "engine/geometry/pose_stats.h"

namespace waymark::detection {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
// Ring confusion: the fitted semi-major axis may differ from the projected rim's by this much.
constexpr double kRimAxisTolerancePx = 1.0;
constexpr double kRimAxisTolerance = 0.05;
std::optional<Eigen::Vector2d> ProjectPoint(const CameraModel& camera, const Pose& pose,
                                            const Eigen::Vector3d& point_object) {
  return camera.Project(pose * point_object);
}

DetectionFlag MakeFlag(std::string rule, double value, double limit, std::string unit,
                       std::string message) {
  return DetectionFlag{std::move(rule), value, limit, std::move(unit), std::move(message)};
}

void SupportAndResidualFlags(const RefinedPose& refined, const std::string& where,
                             const FlagLimits& limits, std::vector<DetectionFlag>& flags) {
  if (refined.edge_support < limits.min_edge_support) {
    flags.push_back(MakeFlag(
        "low_edge_support", 100.0 * refined.edge_support, 100.0 * limits.min_edge_support, "%",
        "Only " + Fixed(100.0 * refined.edge_support, 0) + " % of the model's edges were found " +
            where + " (expected at least " + Fixed(100.0 * limits.min_edge_support, 0) +
            " %). The part may be occluded, out of focus or poorly lit; check the view and the "
            "light."));
  }
  if (refined.residual_px > limits.max_residual_px) {
    flags.push_back(MakeFlag(
        "high_residual", refined.residual_px, limits.max_residual_px, "px",
        "The model's edges lie " + Fixed(refined.residual_px, 2) + " px (RMS) from the image " +
            "edges " + where + " (expected at most " + Fixed(limits.max_residual_px, 2) +
            " px). The pose may be wrong or the part differ from its CAD model; check the "
            "overlay."));
  }
}

// The rotation angle (deg) between two rotations.
double AngleBetweenDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * kRadToDeg;
}

Pose WithRotationAndAnchor(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& anchor_object,
                           const Eigen::Vector3d& anchor_in_camera, const Pose& frames_from) {
  return Pose(rotation, anchor_in_camera - rotation * anchor_object, frames_from.target(),
              frames_from.source());
}

// The verification of one left search candidate (verification.h): every failed rule.
struct CandidateVerdict {
  CandidateEvidence evidence;
  std::vector<DetectionFlag> rejections;
  std::optional<ObjectMatch> right;  // the right image's match (unrefined), when found
};

std::string CandidateName(const ObjectMatch& c) {
  return "The candidate at (" + Fixed(c.position_px.x(), 0) + ", " + Fixed(c.position_px.y(), 0) +
         ") px (score " + Fixed(c.score, 2) + ")";
}

CandidateVerdict VerifyCandidate(const ContourProjector& projector, const StereoRig& rig,
                                 const ShapeModel& right_model, const FramePair& frames,
                                 bool have_right, const ObjectMatch& candidate,
                                 const Eigen::Vector3d& reference_object,
                                 const StereoDetectionOptions& options) {
  const VerifyOptions& verify = options.verify;
  CandidateVerdict verdict;
  CandidateEvidence& e = verdict.evidence;
  e.score = candidate.score;
  e.position_px = candidate.position_px;
  const std::string name = CandidateName(candidate);
  const Pose& a = candidate.camera_from_object;
  // 1. Contour support in the left image at full resolution.
  {
    const EdgeImage edges(
        frames.left, RefinementRegion(projector, rig.left(), a, options.search.refinement, 4.0),
        options.search.refinement.edges);
    const ContourSupport support = MeasureContourSupport(projector, rig.left(), edges, a, verify);
    e.support_left = support.fraction();
    if (support.samples < 12 || support.fraction() < verify.min_support) {
      verdict.rejections.push_back(MakeFlag(
          "low_contour_support", 100.0 * support.fraction(), 100.0 * verify.min_support, "%",
          name + " has image edges along only " + Fixed(100.0 * support.fraction(), 0) +
              " % of the model's contours in the left image (expected at least " +
              Fixed(100.0 * verify.min_support, 0) +
              " %): texture or clutter, not the part. If the part is there, check focus and "
              "light."));
      return verdict;
    }
  }
  if (!have_right) return verdict;
  // 2. The right image's search where the rig maps the candidate.
  SearchOptions right_search = options.search;
  right_search.refine = false;
  right_search.max_matches = 1;
  right_search.min_score = std::min(right_search.min_score, verify.right_min_score);
  right_search.prior = PosePrior{rig.right_from_left() * a, verify.right_position_range_m,
                                 verify.right_angle_range_deg};
  const std::vector<ObjectMatch> right =
      FindShapeModel(right_model, projector, frames.right, rig.right(), right_search);
  e.right_score = right.empty() ? 0.0 : right.front().score;
  if (right.empty()) {
    verdict.rejections.push_back(MakeFlag(
        "no_right_match", 0.0, options.search.min_score, "",
        name + " is not found in the right image where the rig maps it (expected a match within " +
            Fixed(1000.0 * verify.right_position_range_m, 0) +
            " mm): a pattern in one image only, not the part. If the part is there, check the "
            "calibration and the right camera's view."));
    return verdict;
  }
  verdict.right = right.front();
  const Pose& b = right.front().camera_from_object;
  const Pose b_left = rig.right_from_left().inverse() * b;
  const auto pa = rig.left().Project(a * reference_object);
  const auto pb = rig.right().Project(b * reference_object);
  std::optional<Triangulation> tri;
  if (pa && pb) tri = rig.Triangulate(*pa, *pb);
  const double angle_deg = AngleBetweenDeg(a.rotation(), b_left.rotation());
  e.left_right_px = tri ? tri->rms_px : 1e9;
  e.left_right_deg = angle_deg;
  if (!tri || tri->rms_px > verify.max_left_right_px || angle_deg > verify.max_left_right_deg) {
    const bool position = !tri || tri->rms_px > verify.max_left_right_px;
    verdict.rejections.push_back(MakeFlag(
        "left_right_mismatch", position ? (tri ? tri->rms_px : 1e9) : angle_deg,
        position ? verify.max_left_right_px : verify.max_left_right_deg, position ? "px" : "deg",
        name +
            (position ? " and the right image's match are not one point in space (" +
                            (tri ? Fixed(tri->rms_px, 1) + " px" : std::string("no ray")) +
                            " off the epipolar geometry, expected at most " +
                            Fixed(verify.max_left_right_px, 1) + " px)"
                      : " and the right image's match differ by " + Fixed(angle_deg, 1) +
                            "° in orientation (expected at most " +
                            Fixed(verify.max_left_right_deg, 1) + "°)") +
            ": not the part. If the part is there, check the calibration."));
    return verdict;
  }
  // 3. The size of the left match against the triangulated distance, and the stereo pose's
  // contour support in the right image.
  const double mono = (a * reference_object).norm();
  const double stereo = tri->p_in_left.norm();
  const double ratio = std::abs(mono / stereo - 1.0);
  e.depth_ratio = ratio;
  if (ratio > verify.max_depth_ratio) {
    verdict.rejections.push_back(
        MakeFlag("depth_mismatch", 100.0 * ratio, 100.0 * verify.max_depth_ratio, "%",
                 name + " has the size of a part at " + Fixed(1000.0 * mono, 0) +
                     " mm but both images place it at " + Fixed(1000.0 * stereo, 0) +
                     " mm (expected within " + Fixed(100.0 * verify.max_depth_ratio, 0) +
                     " %): a pattern of the wrong size, not the part."));
    return verdict;
  }
  // The stereo pose: the triangulated reference point, the mean of both orientations (a mono
  // match's tilt is its weak direction: the two differ by up to ~11° unrefined).
  const Eigen::Matrix3d mean =
      MeanRotation({Eigen::Quaterniond(a.rotation()), Eigen::Quaterniond(b_left.rotation())},
                   {1.0, 1.0})
          .toRotationMatrix();
  const Pose stereo_pose = WithRotationAndAnchor(mean, reference_object, tri->p_in_left, a);
  const Pose right_pose = rig.right_from_left() * stereo_pose;
  const EdgeImage edges(
      frames.right,
      RefinementRegion(projector, rig.right(), right_pose, options.search.refinement, 4.0),
      options.search.refinement.edges);
  const ContourSupport support =
      MeasureContourSupport(projector, rig.right(), edges, right_pose, verify);
  e.support_right = support.fraction();
  if (support.samples < 12 || support.fraction() < verify.min_right_support) {
    verdict.rejections.push_back(MakeFlag(
        "low_right_support", 100.0 * support.fraction(), 100.0 * verify.min_right_support, "%",
        name + " placed by both images has image edges along only " +
            Fixed(100.0 * support.fraction(), 0) +
            " % of the model's contours in the right image (expected at least " +
            Fixed(100.0 * verify.min_right_support, 0) + " %): not the part."));
  }
  return verdict;
}

}  // namespace

std::vector<std::string> FlagLimits::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(max_left_right_mm > 0.0, "max_left_right_mm", max_left_right_mm, "must be > 0");
  check(max_left_right_deg > 0.0, "max_left_right_deg", max_left_right_deg, "must be > 0");
  check(min_edge_support >= 0.0 && min_edge_support <= 1.0, "min_edge_support", min_edge_support,
        "must be in [0, 1]");
  check(max_ellipse_residual_px > 0.0, "max_ellipse_residual_px", max_ellipse_residual_px,
        "must be > 0");
  check(max_residual_px > 0.0, "max_residual_px", max_residual_px, "must be > 0");
  check(min_rim_coverage >= 0.0 && min_rim_coverage <= 1.0, "min_rim_coverage", min_rim_coverage,
        "must be in [0, 1]");
  return problems;
}

std::vector<std::string> StereoDetectionOptions::Validate() const {
  std::vector<std::string> problems;
  for (const auto& p : search.Validate()) problems.push_back("search." + p);
  for (const auto& p : flags.Validate()) problems.push_back("flags." + p);
  for (const auto& p : verify.Validate()) problems.push_back("verify." + p);
  if (prior) {
    const ProblemCollector check{problems};
    check(prior->position_range_m > 0.0, "prior.position_range_m", prior->position_range_m,
          "must be > 0");
    check(prior->angle_range_deg > 0.0 && prior->angle_range_deg <= 180.0, "prior.angle_range_deg",
          prior->angle_range_deg, "must be in (0, 180]");
  }
  return problems;
}

ObjectDetector::ObjectDetector(cad::CadModel model, ShapeModel left_model, ShapeModel right_model,
                               StereoRig rig)
    : model_(std::move(model)),
      left_model_(std::move(left_model)),
      right_model_(std::move(right_model)),
      rig_(std::move(rig)),
      projector_(model_.mesh) {
  if (model_.feature_hole >= static_cast<int>(model_.holes.size()) || model_.feature_hole < -1) {
    ThrowInvalidArgument("ObjectDetector: feature_hole " + std::to_string(model_.feature_hole) +
                         " is not an index into the model's " +
                         std::to_string(model_.holes.size()) + " holes");
  }
}

std::optional<StereoObjectDetection> ObjectDetector::Detect(
    const FramePair& frames, const StereoDetectionOptions& options) const {
  return Run(frames, options, nullptr);
}

DetectionAttempt ObjectDetector::Attempt(const FramePair& frames,
                                         const StereoDetectionOptions& options) const {
  const auto start = std::chrono::steady_clock::now();
  DetectionAttempt attempt;
  attempt.detection = Run(frames, options, &attempt);
  attempt.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return attempt;
}

std::optional<StereoObjectDetection> ObjectDetector::Run(const FramePair& frames,
                                                         const StereoDetectionOptions& options,
                                                         DetectionAttempt* attempt) const {
  const auto start = std::chrono::steady_clock::now();
  ThrowIfProblems("object detection options", options.Validate());
  const StereoMethod method = options.method;
  const bool stereo = method != StereoMethod::kSbm;
  {
    std::vector<std::string> problems;
    auto check_image = [&](const Image8& image, const CameraModel& camera, const char* side) {
      if (image.width != camera.width() || image.height != camera.height()) {
        problems.push_back(std::string(side) + " image: expected " +
                           std::to_string(camera.width()) + " x " +
                           std::to_string(camera.height()) + " px (the calibration), got " +
                           std::to_string(image.width) + " x " + std::to_string(image.height));
      }
    };
    check_image(frames.left, rig_.left(), "left");
    if (stereo) check_image(frames.right, rig_.right(), "right");
    if ((method == StereoMethod::kEct || method == StereoMethod::kJoint) &&
        model_.feature_hole < 0) {
      problems.push_back("method " + std::string(ToString(method)) + ": the CAD model '" +
                         model_.name +
                         "' has no feature hole to triangulate; confirm a hole or use sbm-sot");
    }
    ThrowIfProblems("object detection", problems);
  }

  StereoObjectDetection result;
  result.method = method;
  const FlagLimits& limits = options.flags;
  auto finish = [&]() {
    result.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
  };

  // SBM in the left image (4.3.1): its candidates verified (verification.h) before refinement,
  // best first; the first that passes is refined.
  const VerifyOptions& verify = options.verify;
  SearchOptions left_search = options.search;
  left_search.prior = options.prior;
  if (verify.enabled) {
    left_search.refine = false;
    left_search.max_matches = std::max(left_search.max_matches, verify.candidates);
  }
  const std::vector<ObjectMatch> left =
      FindShapeModel(left_model_, projector_, frames.left, rig_.left(), left_search);
  if (left.empty()) return std::nullopt;
  std::optional<ObjectMatch> verified_right;  // the right match found by the verification
  if (!verify.enabled) {
    result.left = left.front();
  } else {
    const bool have_right =
        frames.right.width == rig_.right().width() && frames.right.height == rig_.right().height();
    std::vector<DetectionFlag> rejections;
    std::optional<std::size_t> accepted;
    for (std::size_t i = 0; i < left.size() && !accepted; ++i) {
      CandidateVerdict v = VerifyCandidate(projector_, rig_, right_model_, frames, have_right,
                                           left[i], left_model_.reference_object_m, options);
      v.evidence.accepted = v.rejections.empty();
      if (attempt) attempt->candidates.push_back(v.evidence);
      if (v.rejections.empty()) {
        accepted = i;
        verified_right = std::move(v.right);
      } else {
        rejections.insert(rejections.end(), v.rejections.begin(), v.rejections.end());
      }
    }
    if (attempt) attempt->rejections = rejections;
    if (!accepted) return std::nullopt;
    result.rejected = std::move(rejections);
    ObjectMatch m = left[*accepted];
    if (options.search.refine) {
      const EdgeImage edges(frames.left,
                            RefinementRegion(projector_, rig_.left(), m.camera_from_object,
                                             options.search.refinement),
                            options.search.refinement.edges);
      m.refined = RefinePose(projector_, rig_.left(), edges, m.camera_from_object,
                             options.search.refinement);
      m.camera_from_object = m.refined.camera_from_object;
    }
    result.left = m;
    if (verified_right && options.search.refine && stereo) {
      ObjectMatch& r = *verified_right;
      const EdgeImage edges(frames.right,
                            RefinementRegion(projector_, rig_.right(), r.camera_from_object,
                                             options.search.refinement),
                            options.search.refinement.edges);
      r.refined = RefinePose(projector_, rig_.right(), edges, r.camera_from_object,
                             options.search.refinement);
      r.camera_from_object = r.refined.camera_from_object;
    }
  }
  const Pose& a = result.left->camera_from_object;  // ^{c1}A_o
  if (method == StereoMethod::kSbm) {
    result.camera_from_object = a;
    result.covariance = result.left->refined.covariance;
    SupportAndResidualFlags(result.left->refined, "in the left image", limits, result.flags);
    return finish();
  }

  // SBM in the right image, on its own (a prior mapped into the right camera).
  SearchOptions right_search = options.search;
  right_search.prior = std::nullopt;
  if (options.prior) {
    PosePrior prior = *options.prior;
    prior.camera_from_object = rig_.right_from_left() * prior.camera_from_object;
    right_search.prior = prior;
  }
  if (verified_right) {
    result.right = std::move(verified_right);
  } else {
    const std::vector<ObjectMatch> right =
        FindShapeModel(right_model_, projector_, frames.right, rig_.right(), right_search);
    if (right.empty()) return std::nullopt;
    result.right = right.front();
  }
  const Pose& b = result.right->camera_from_object;          // ^{c2}B_o
  const Pose b_left = rig_.right_from_left().inverse() * b;  // ^{c1}B_o
  SupportAndResidualFlags(result.left->refined, "in the left image", limits, result.flags);
  SupportAndResidualFlags(result.right->refined, "in the right image", limits, result.flags);

  // SOT (4.3.2): the object origin of both poses projected (Eq. 55) and triangulated; the
  // orientation the proper rotation mean of ^{c1}A_o and ^{c1}B_o (not Eq. 56's Euler mean).
  const Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  const auto a1 = ProjectPoint(rig_.left(), a, origin);
  const auto b2 = ProjectPoint(rig_.right(), b, origin);
  std::optional<Triangulation> origin_tri;
  if (a1 && b2) origin_tri = rig_.Triangulate(*a1, *b2);
  const Eigen::Quaterniond mean_rotation = MeanRotation(
      {Eigen::Quaterniond(a.rotation()), Eigen::Quaterniond(b_left.rotation())}, {1.0, 1.0});
  const Eigen::Matrix3d sot_rotation = mean_rotation.toRotationMatrix();
  const Eigen::Matrix3d rot_cov_a = result.left->refined.covariance.topLeftCorner<3, 3>();
  const Eigen::Matrix3d rot_cov_b =
      internal::RotationCovarianceInLeft(rig_, result.right->refined.covariance);

  // left_right_disagreement.
  {
    const double angle_deg = AngleBetweenDeg(a.rotation(), b_left.rotation());
    double lateral_mm = std::numeric_limits<double>::infinity();
    double depth_mm = std::numeric_limits<double>::infinity();
    if (origin_tri) {
      const double z = origin_tri->p_in_left.z();
      lateral_mm = 1000.0 * origin_tri->rms_px * z / rig_.left().intrinsics().fx;
      depth_mm =
          1000.0 * std::max(std::abs((a * origin).z() - z), std::abs(b_left.translation().z() - z));
    }
    const double depth_limit_mm = 10.0 * limits.max_left_right_mm;
    if (!(lateral_mm <= limits.max_left_right_mm) || !(depth_mm <= depth_limit_mm)) {
      const bool lateral = !(lateral_mm <= limits.max_left_right_mm);
      result.flags.push_back(MakeFlag(
          "left_right_disagreement", lateral ? lateral_mm : depth_mm,
          lateral ? limits.max_left_right_mm : depth_limit_mm, "mm",
          lateral
              ? "The part found in the left and the right image is not the same point in "
                "space: their origins are " +
                    Fixed(lateral_mm, 2) + " mm apart across the line of sight (expected at most " +
                    Fixed(limits.max_left_right_mm, 2) +
                    " mm). One image may show another part or a wrong match; check both "
                    "overlays and the calibration."
              : "The left and right images put the part at depths " + Fixed(depth_mm, 1) +
                    " mm apart from the triangulated depth (expected at most " +
                    Fixed(depth_limit_mm, 1) +
                    " mm). One image may show a wrong match; check both overlays."));
    } else if (angle_deg > limits.max_left_right_deg) {
      result.flags.push_back(MakeFlag(
          "left_right_disagreement", angle_deg, limits.max_left_right_deg, "deg",
          "The part's orientation found in the left and the right image differs by " +
              Fixed(angle_deg, 2) + "° (expected at most " + Fixed(limits.max_left_right_deg, 2) +
              "°). One match may be flipped or wrong; check both overlays."));
    }
  }
  if (!origin_tri) {
    // Nothing to triangulate: keep the left pose, flagged above.
    result.camera_from_object = a;
    result.covariance = result.left->refined.covariance;
    return finish();
  }
  const Pose sot = WithRotationAndAnchor(sot_rotation, origin, origin_tri->p_in_left, a);
  {
    Eigen::Matrix3d point_cov = Eigen::Matrix3d::Identity() * 1e-6;
    if (const auto j = internal::TriangulationJacobian(rig_, *a1, *b2)) {
      Eigen::Matrix4d pixel_cov = Eigen::Matrix4d::Zero();
      pixel_cov.topLeftCorner<2, 2>() = internal::ProjectedPointCovariance(
          rig_.left(), a, result.left->refined.covariance, origin);
      pixel_cov.bottomRightCorner<2, 2>() = internal::ProjectedPointCovariance(
          rig_.right(), b, result.right->refined.covariance, origin);
      point_cov = *j * pixel_cov * j->transpose();
    }
    // The equal-weight mean of two independent rotation estimates.
    const Eigen::Matrix3d rotation_cov = 0.25 * (rot_cov_a + rot_cov_b);
    result.covariance = internal::ComposeCovariance(rotation_cov, point_cov, origin_tri->p_in_left);
  }
  result.camera_from_object = sot;
  if (method == StereoMethod::kSot) return finish();

  // ECT (4.3.3): the rim ellipse in both images, from each image's own SBM pose. The rim
  // edges are taken from an unsmoothed edge image: a chamfer is a few pixels wide, and smoothing
  // makes its two rings pull on each other (0.15–0.3 px of centre bias at 1280 x 1024). Of the
  // rims on the feature's axis (both rings of a chamfer) the one seen on more of its circle is
  // used: which ring shows depends on the light.
  EdgeOptions rim_edge_options = options.search.refinement.edges;
  rim_edge_options.smoothing_sigma_px = 0.0;
  const EdgeImage left_rim_edges(frames.left, rim_edge_options);
  const EdgeImage right_rim_edges(frames.right, rim_edge_options);
  struct RimCandidate {
    int hole = -1;
    internal::RimObservation left, right;
    std::optional<internal::RimEllipse> fit_left, fit_right;
    double coverage = 0.0;  // the smaller of both images
  };
  auto coverage_of = [](const internal::RimObservation& rim,
                        const std::optional<internal::RimEllipse>& fit) {
    return rim.visible > 0 ? static_cast<double>(fit ? fit->fit.points : 0) / rim.visible : 0.0;
  };
  std::optional<RimCandidate> chosen;
  for (int index : internal::CoaxialRims(model_, model_.feature_hole)) {
    const cad::HoleFeature& rim = model_.holes[static_cast<std::size_t>(index)];
    RimCandidate c;
    c.hole = index;
    c.left = internal::SearchRim(rig_.left(), left_rim_edges, a, rim, &projector_.mesh());
    c.right = internal::SearchRim(rig_.right(), right_rim_edges, b, rim, &projector_.mesh());
    c.fit_left = internal::FitRimEllipse(rig_.left(), c.left.found_raw_px);
    c.fit_right = internal::FitRimEllipse(rig_.right(), c.right.found_raw_px);
    c.coverage = std::min(coverage_of(c.left, c.fit_left), coverage_of(c.right, c.fit_right));
    if (!chosen || c.coverage > chosen->coverage + 0.05) chosen = std::move(c);
  }
  const cad::HoleFeature& hole = model_.holes[static_cast<std::size_t>(chosen->hole)];
  const internal::RimObservation& rim_left = chosen->left;
  const internal::RimObservation& rim_right = chosen->right;
  const std::optional<internal::RimEllipse>& fit_left = chosen->fit_left;
  const std::optional<internal::RimEllipse>& fit_right = chosen->fit_right;
  if (fit_left) result.ellipse_left = fit_left->fit;
  if (fit_right) result.ellipse_right = fit_right->fit;

  // shadowed_chamfer and ellipse_residual, per image.
  bool rim_usable = fit_left.has_value() && fit_right.has_value();
  auto rim_flags = [&](const internal::RimObservation& rim,
                       const std::optional<internal::RimEllipse>& fit, const std::string& side) {
    const double coverage = coverage_of(rim, fit);
    if (coverage < limits.min_rim_coverage) {
      rim_usable = false;
      result.flags.push_back(MakeFlag(
          "shadowed_chamfer", 100.0 * coverage, 100.0 * limits.min_rim_coverage, "%",
          "The hole's rim was found on only " + Fixed(100.0 * coverage, 0) + " % of its circle " +
              "in the " + side + " image (expected at least " +
              Fixed(100.0 * limits.min_rim_coverage, 0) +
              " %). A shadow or glare may cover the chamfer; light the hole more evenly."));
      return;
    }
    const double axis_error = std::abs(fit->fit.semi_major_px - rim.model_semi_major_px);
    const double axis_limit =
        std::max(kRimAxisTolerancePx, kRimAxisTolerance * rim.model_semi_major_px);
    if (axis_error > axis_limit) {
      rim_usable = false;
      result.flags.push_back(MakeFlag(
          "shadowed_chamfer", axis_error, axis_limit, "px",
          "The ellipse found at the hole in the " + side + " image is " + Fixed(axis_error, 1) +
              " px larger or smaller than the hole's rim (expected within " + Fixed(axis_limit, 1) +
              " px): the other edge of the chamfer or a shadow edge was taken for the rim. "
              "Light the hole more evenly."));
    }
    if (fit->fit.residual_px > limits.max_ellipse_residual_px) {
      result.flags.push_back(
          MakeFlag("ellipse_residual", fit->fit.residual_px, limits.max_ellipse_residual_px, "px",
                   "The hole's rim points lie " + Fixed(fit->fit.residual_px, 2) +
                       " px (RMS) from their ellipse in the " + side + " image (expected at most " +
                       Fixed(limits.max_ellipse_residual_px, 2) +
                       " px). The rim may be damaged, dirty or partly hidden; check the hole."));
    }
  };
  rim_flags(rim_left, fit_left, "left");
  rim_flags(rim_right, fit_right, "right");

  Pose ect = sot;
  std::optional<Eigen::Vector3d> rim_centre_in_left;  // triangulated, when the rim was usable
  if (rim_usable) {
    // Triangulate the corrected centres (the ellipse centre is not the projected circle centre).
    const auto centre =
        internal::TriangulateRimCentre(rig_, fit_left->conic_ideal, fit_right->conic_ideal,
                                       sot_rotation, sot * hole.centre_m, hole);
    const std::optional<Triangulation> centre_tri =
        centre ? std::optional<Triangulation>(centre->triangulation) : std::nullopt;
    const Eigen::Vector2d cl = centre ? centre->left_px : Eigen::Vector2d::Zero();
    const Eigen::Vector2d cr = centre ? centre->right_px : Eigen::Vector2d::Zero();
    if (centre_tri) {
      // Eq. 59: the orientation weighted by how well each SBM pose agrees with the triangulated
      // feature point; a weighted proper rotation mean (not Euler angles).
      const internal::Eq59Weights w =
          internal::Eq59(rig_, a, b, hole.centre_m, centre_tri->p_in_left);
      const Eigen::Matrix3d rotation =
          MeanRotation({Eigen::Quaterniond(a.rotation()), Eigen::Quaterniond(b_left.rotation())},
                       {w.w_a, w.w_b})
              .toRotationMatrix();
      ect = WithRotationAndAnchor(rotation, hole.centre_m, centre_tri->p_in_left, sot);
      rim_centre_in_left = centre_tri->p_in_left;
      // Covariance: the centre from the rim fit (a full-circle fit's centre has variance about
      // 2 sigma^2 / N per axis), the rotation the weighted combination of both.
      Eigen::Matrix3d point_cov = Eigen::Matrix3d::Identity() * 1e-8;
      if (const auto j = internal::TriangulationJacobian(rig_, cl, cr)) {
        Eigen::Matrix4d pixel_cov = Eigen::Matrix4d::Zero();
        const double sl = std::max(fit_left->fit.residual_px, 0.05);
        const double sr = std::max(fit_right->fit.residual_px, 0.05);
        pixel_cov.topLeftCorner<2, 2>() =
            Eigen::Matrix2d::Identity() * 2 * sl * sl / fit_left->fit.points;
        pixel_cov.bottomRightCorner<2, 2>() =
            Eigen::Matrix2d::Identity() * 2 * sr * sr / fit_right->fit.points;
        point_cov = *j * pixel_cov * j->transpose();
      }
      const double sum = w.w_a + w.w_b;
      const Eigen::Matrix3d rotation_cov =
          (w.w_a * w.w_a * rot_cov_a + w.w_b * w.w_b * rot_cov_b) / (sum * sum);
      result.covariance =
          internal::ComposeCovariance(rotation_cov, point_cov, centre_tri->p_in_left);
    }
  }
  result.camera_from_object = ect;
  if (method == StereoMethod::kEct) return finish();

  // Joint: all six parameters on the edge distances of both images and the rim points.
  std::optional<HoleObservation> hole_obs;
  if (rim_usable) {
    HoleObservation h;
    h.centre_object_m = hole.centre_m;
    h.axis_object = hole.axis.normalized();
    h.radius_m = hole.radius_m;
    h.rim_left_px = fit_left->fit.rim_px;
    h.rim_right_px = fit_right->fit.rim_px;
    hole_obs = std::move(h);
  }
  const EdgeImage left_edges(frames.left, options.search.refinement.edges);
  const EdgeImage right_edges(frames.right, options.search.refinement.edges);
  const RefinedPose joint = RefinePoseStereo(projector_, rig_, left_edges, right_edges, ect,
                                             hole_obs, options.search.refinement);
  result.joint = joint;
  result.camera_from_object = joint.camera_from_object;
  result.covariance = joint.covariance;
  SupportAndResidualFlags(joint, "in the joint stereo refinement", limits, result.flags);
  if (rim_centre_in_left) {
    // The refined pose must keep the hole where both rim ellipses triangulate it.
    const double moved_mm =
        1000.0 * (joint.camera_from_object * hole.centre_m - *rim_centre_in_left).norm();
    if (moved_mm > limits.max_left_right_mm) {
      result.flags.push_back(MakeFlag(
          "ellipse_residual", moved_mm, limits.max_left_right_mm, "mm",
          "The joint refinement puts the hole " + Fixed(moved_mm, 2) +
              " mm from where its rim ellipses in both images place it (expected at most " +
              Fixed(limits.max_left_right_mm, 2) +
              " mm). The part's edges may differ from the CAD model (rounded or worn edges); "
              "prefer the sbm-ect pose or check the overlay."));
    }
  }
  return finish();
}

}  // namespace waymark::detection

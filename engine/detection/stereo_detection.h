// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// engine/detection: the object's pose from the stereo pair (thesis 4.3.2–4.3.3 and beyond):
//   kSbm    SBM in the left image alone (4.3.1);
//   kSot    SBM in both images, the object origin triangulated, the orientation a proper rotation
//           mean of both poses (4.3.2);
//   kEct    the hole's ellipse fitted to subpixel edge points in both images (direct least
//           squares with the ellipse constraint, Eq. 57–58, on undistorted points), its centre
//           triangulated, the orientation weighted by Eq. 59 (4.3.3);
//   kJoint  a joint stereo refinement of all six parameters on the edge distances in both images
//           and the hole's rim (beyond the thesis).
// Every detection carries evidence and automatic outlier flags that say why.
//
// Frames: camera_from_object maps OCS to the left camera frame (CCS).

#include <optional>
#include <string>
#include <vector>

#include "engine/cad/cad_model.h"
#include "engine/camera/frame_pair.h"
#include "engine/camera/stereo_rig.h"
#include "engine/detection/pose_refinement.h"
#include "engine/detection/shape_model.h"
#include "engine/detection/shape_search.h"
#include "engine/detection/verification.h"
#include "engine/geometry/pose.h"

namespace waymark::detection {

enum class StereoMethod { kSbm, kSot, kEct, kJoint };
const char* ToString(StereoMethod method);  // "sbm", "sbm-sot", "sbm-ect", "joint"
std::optional<StereoMethod> StereoMethodFromString(const std::string& text);

// Why a detection is suspect (rule ids are stable: tests, the map's proposals and the GUI use
// them): "left_right_disagreement", "low_edge_support", "ellipse_residual", "shadowed_chamfer",
// "high_residual".
struct DetectionFlag {
  std::string rule;
  double value = 0.0;
  double limit = 0.0;
  std::string unit;     // "mm", "deg", "px", "%"
  std::string message;  // plain sentence for the technician
};

// A fitted ellipse in one image (raw pixels for centre and axes; fit on undistorted points).
struct EllipseFit {
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();
  double semi_major_px = 0.0, semi_minor_px = 0.0, angle_rad = 0.0;
  double residual_px = 0.0;  // RMS algebraic-to-geometric distance of the rim points
  int points = 0;
  std::vector<Eigen::Vector2d> rim_px;  // the subpixel rim points used (raw)
};

struct FlagLimits {
  double max_left_right_mm = 0.5;   // left/right SBM origin disagreement after triangulation
  double max_left_right_deg = 1.0;  // left/right SBM orientation disagreement
  double min_edge_support = 0.6;    // fraction of model samples with an image edge
  double max_ellipse_residual_px = 0.3;
  double max_residual_px = 1.0;   // refinement RMS
  double min_rim_coverage = 0.7;  // fraction of the visible rim with an edge point (ECT)

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

struct StereoDetectionOptions {
  StereoMethod method = StereoMethod::kEct;
  SearchOptions search;  // per image (its prior is replaced by `prior` mapped into each camera)
  std::optional<PosePrior> prior;  // in the left camera frame
  FlagLimits flags;
  // Candidates of the left search are verified (verification.h) before refinement; the first
  // that passes is the detection, the others are reported as rejections.
  VerifyOptions verify;

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

struct StereoObjectDetection {
  StereoMethod method = StereoMethod::kEct;
  Pose camera_from_object;                 // OCS -> CCS
  Matrix6d covariance = Matrix6d::Zero();  // [rx ry rz tx ty tz], rad and m
  std::optional<ObjectMatch> left, right;  // the per-image SBM matches (right in its own frame)
  std::optional<EllipseFit> ellipse_left, ellipse_right;
  std::optional<RefinedPose> joint;  // kJoint's refinement evidence
  std::vector<DetectionFlag> flags;  // empty: no suspicion
  double seconds = 0.0;              // wall time of Detect
  // Better-scoring search candidates rejected by the verification before this one was accepted.
  std::vector<DetectionFlag> rejected;
  bool flagged() const { return !flags.empty(); }
};

// What the verification measured of one left search candidate (-1: not measured, because an
// earlier rule rejected it or there is no right image).
struct CandidateEvidence {
  double score = 0.0;  // SBM score in the left image
  Eigen::Vector2d position_px = Eigen::Vector2d::Zero();
  double support_left = -1.0;    // contour support fraction, left image
  double right_score = -1.0;     // the right image's match (0: none found)
  double left_right_px = -1.0;   // reprojection RMS of the triangulated reference point
  double left_right_deg = -1.0;  // orientation difference
  double depth_ratio = -1.0;     // |mono / triangulated distance - 1|
  double support_right = -1.0;   // contour support fraction of the stereo pose, right image
  bool accepted = false;
};

// A detection, or why there is none: every search candidate's failed verification rules.
struct DetectionAttempt {
  std::optional<StereoObjectDetection> detection;
  std::vector<CandidateEvidence> candidates;  // left search candidates looked at, best first
  std::vector<DetectionFlag> rejections;      // of the rejected candidates (in candidate order)
  double seconds = 0.0;
};

// Holds the CAD model, its contour projector and one shape model per camera; thread-compatible
// (Detect is const).
class ObjectDetector {
 public:
  ObjectDetector(cad::CadModel model, ShapeModel left_model, ShapeModel right_model, StereoRig rig);

  // nullopt when the object is not found (in the left image, or in both for kSot/kEct/kJoint).
  std::optional<StereoObjectDetection> Detect(const FramePair& frames,
                                              const StereoDetectionOptions& options = {}) const;
  // Detect with the verification's evidence: why candidates were rejected.
  DetectionAttempt Attempt(const FramePair& frames,
                           const StereoDetectionOptions& options = {}) const;

  const cad::CadModel& model() const { return model_; }
  const StereoRig& rig() const { return rig_; }
  const ContourProjector& projector() const { return projector_; }

 private:
  std::optional<StereoObjectDetection> Run(const FramePair& frames,
                                           const StereoDetectionOptions& options,
                                           DetectionAttempt* attempt) const;

  cad::CadModel model_;
  ShapeModel left_model_, right_model_;
  StereoRig rig_;
  ContourProjector projector_;
};

// Direct least-squares ellipse fit with the ellipse constraint 4ac - b^2 = 1 (Eq. 57–58).
// Points in any consistent coordinates; nullopt for fewer than 6 points or a degenerate conic.
struct Conic {
  double a = 0, b = 0, c = 0, d = 0, e = 0, f = 0;  // a x^2 + b xy + c y^2 + d x + e y + f = 0
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double semi_major = 0, semi_minor = 0, angle_rad = 0;
};
std::optional<Conic> FitEllipseDirect(const std::vector<Eigen::Vector2d>& points);

}  // namespace waymark::detection

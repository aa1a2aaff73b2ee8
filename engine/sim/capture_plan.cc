// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/sim/capture_plan.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "engine/core/errors.h"
#include "engine/core/random.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"

namespace waymark::sim {

std::vector<std::string> StereoCapturePlanOptions::Validate() const {
  std::vector<std::string> problems;
  const ProblemCollector check{problems};
  check(view_count >= 1 && view_count <= 10000, "view_count", view_count, "must be in [1, 10000]");
  check(flat_fraction >= 0.0 && flat_fraction <= 1.0, "flat_fraction", flat_fraction,
        "must be in [0, 1]");
  check(max_tilt_deg >= 0.0 && max_tilt_deg < 80.0, "max_tilt_deg", max_tilt_deg,
        "must be in [0, 80)");
  check(min_tilt_deg >= 0.0 && min_tilt_deg <= max_tilt_deg, "min_tilt_deg", min_tilt_deg,
        "must be in [0, max_tilt_deg]");
  check(max_view_angle_deg > 0.0 && max_view_angle_deg < 90.0, "max_view_angle_deg",
        max_view_angle_deg, "must be in (0, 90)");
  check(image_margin >= 0.0 && image_margin < 0.25, "image_margin", image_margin,
        "must be in [0, 0.25)");
  check(max_blur_px > 0.0, "max_blur_px", max_blur_px, "must be > 0");
  check(min_fill > 0.0 && min_fill < max_fill, "min_fill", min_fill, "must be in (0, max_fill)");
  check(max_fill > 0.0 && max_fill <= 1.0, "max_fill", max_fill, "must be in (0, 1]");
  check(outline_samples >= 2 && outline_samples <= 1000, "outline_samples", outline_samples,
        "must be in [2, 1000]");
  return problems;
}

namespace {

// The rig as the planner needs it: true models, the right camera in the left frame.
struct Rig {
  CameraModel left;
  CameraModel right;
  Pose right_from_left;
  Eigen::Vector3d right_centre_in_left = Eigen::Vector3d::Zero();
  const CameraOptions* left_options = nullptr;
  const CameraOptions* right_options = nullptr;
  bool defocus = true;
};

Rig MakeRig(const Scenario& scenario) {
  Rig rig;
  rig.left = scenario.rig.left.Model();
  rig.right = scenario.rig.right.Model();
  rig.right_from_left = scenario.right_from_left().WithFrames({}, {});
  rig.right_centre_in_left = scenario.rig.left_from_right.translation();
  rig.left_options = &scenario.rig.left;
  rig.right_options = &scenario.rig.right;
  rig.defocus = scenario.render.defocus;
  return rig;
}

// The plate body's outline (plate frame, z = 0), `per_side` points per side, corners included.
std::vector<Eigen::Vector3d> Outline(const pattern::PlanarPattern& plate, int per_side) {
  const Eigen::Vector2d lo = plate.extent_min();
  const Eigen::Vector2d hi = plate.extent_max();
  const Eigen::Vector2d corners[4] = {lo, {hi.x(), lo.y()}, hi, {lo.x(), hi.y()}};
  std::vector<Eigen::Vector3d> points;
  for (int side = 0; side < 4; ++side) {
    const Eigen::Vector2d& a = corners[side];
    const Eigen::Vector2d& b = corners[(side + 1) % 4];
    for (int i = 0; i < per_side; ++i) {  // the next side adds b
      const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(i) / per_side);
      points.emplace_back(p.x(), p.y(), 0.0);
    }
  }
  return points;
}

// Distance of a pixel from the nearest image border (the half-pixel border included); negative
// outside, with the border it crosses.
double BorderDistance(const CameraModel& camera, const Eigen::Vector2d& px, std::string& border) {
  const double left = px.x() + 0.5;
  const double right = camera.width() - 0.5 - px.x();
  const double top = px.y() + 0.5;
  const double bottom = camera.height() - 0.5 - px.y();
  double d = left;
  border = "left";
  if (right < d) d = right, border = "right";
  if (top < d) d = top, border = "top";
  if (bottom < d) d = bottom, border = "bottom";
  return d;
}

double ViewAngleDeg(const Eigen::Vector3d& normal, const Eigen::Vector3d& centre,
                    const Eigen::Vector3d& camera_centre) {
  const Eigen::Vector3d to_camera = (camera_centre - centre).normalized();
  return DegFromRad(std::acos(std::clamp(normal.dot(to_camera), -1.0, 1.0)));
}

PlacementVisibility Check(const Rig& rig, const std::vector<Eigen::Vector3d>& outline,
                          const Pose& left_from_plate, const StereoCapturePlanOptions& options) {
  PlacementVisibility v;
  const Eigen::Vector3d normal = left_from_plate.rotation().col(2);
  const Eigen::Vector3d centre = left_from_plate.translation();
  const double angle_left = ViewAngleDeg(normal, centre, Eigen::Vector3d::Zero());
  const double angle_right = ViewAngleDeg(normal, centre, rig.right_centre_in_left);
  v.max_view_angle_deg = std::max(angle_left, angle_right);
  v.left_margin_px = std::numeric_limits<double>::infinity();
  v.right_margin_px = std::numeric_limits<double>::infinity();
  std::string problem;
  struct Side {
    const char* name;
    const CameraModel* camera;
    const CameraOptions* camera_options;
    double* margin;
    std::string border;
  };
  Side sides[2] = {{"left", &rig.left, rig.left_options, &v.left_margin_px, ""},
                   {"right", &rig.right, rig.right_options, &v.right_margin_px, ""}};
  for (const Eigen::Vector3d& q : outline) {
    const Eigen::Vector3d p_left = left_from_plate * q;
    const Eigen::Vector3d p_right = rig.right_from_left * p_left;
    for (Side& side : sides) {
      const Eigen::Vector3d& p = side.camera == &rig.left ? p_left : p_right;
      if (rig.defocus) {
        v.max_blur_px = std::max(v.max_blur_px, side.camera_options->BlurDiameterPx(p.z()));
      }
      const auto px = side.camera->Project(p);
      if (!px) {
        if (problem.empty()) {
          problem = std::string(side.name) +
                    " image: part of the plate is behind the camera or beyond the lens's field";
        }
        *side.margin = -std::numeric_limits<double>::infinity();
        continue;
      }
      std::string border;
      const double d = BorderDistance(*side.camera, *px, border);
      if (d < *side.margin) {
        *side.margin = d;
        side.border = border;
      }
    }
  }
  for (const Side& side : sides) {
    const double need = options.image_margin * side.camera->width();
    if (problem.empty() && std::isfinite(*side.margin) && *side.margin < need) {
      problem = *side.margin < 0.0
                    ? std::string(side.name) + " image: the plate crosses the " + side.border +
                          " border by " + Fixed(-*side.margin, 0) + " px"
                    : std::string(side.name) + " image: the plate comes within " +
                          Fixed(*side.margin, 0) + " px of the " + side.border + " border (" +
                          Fixed(need, 0) + " px kept free)";
    }
  }
  if (problem.empty() && v.max_view_angle_deg > options.max_view_angle_deg) {
    problem = "a camera sees the plate at " + Fixed(v.max_view_angle_deg, 1) + "° (at most " +
              Fixed(options.max_view_angle_deg, 1) + "°)";
  }
  if (problem.empty() && rig.defocus && v.max_blur_px > options.max_blur_px) {
    problem = "part of the plate is blurred by " + Fixed(v.max_blur_px, 1) + " px (at most " +
              Fixed(options.max_blur_px, 1) + " px): outside the depth of field";
  }
  v.visible = problem.empty();
  v.problem = problem;
  return v;
}

// Van der Corput radical inverse of i in `base`: the Halton sequence's coordinates.
double RadicalInverse(int i, int base) {
  double result = 0.0;
  double f = 1.0 / base;
  for (int n = i; n > 0; n /= base, f /= base) result += f * (n % base);
  return result;
}

// Where the k-th placement of a group (k = 1, 2, ...) aims, in [-1, 1]^2 across the left image:
// first the four corners, then the four edges (the image's borders are where distortion is
// learnt, and where a plate pulled back towards the middle still covers the most), then the
// middle, each jittered a little; then a shifted Halton sequence.
Eigen::Vector2d Target(int k, const Eigen::Vector2d& shift, Random& rng) {
  static const double kGrid[9][2] = {{-1, -1}, {1, 1},  {1, -1}, {-1, 1}, {0, -1},
                                     {0, 1},   {-1, 0}, {1, 0},  {0, 0}};
  const double jitter_x = rng.Uniform(-0.1, 0.1);
  const double jitter_y = rng.Uniform(-0.1, 0.1);
  if (k <= 9) {
    const double* g = kGrid[k - 1];
    return {std::clamp(g[0] + jitter_x, -1.0, 1.0), std::clamp(g[1] + jitter_y, -1.0, 1.0)};
  }
  return {2.0 * std::fmod(RadicalInverse(k - 9, 2) + shift.x(), 1.0) - 1.0,
          2.0 * std::fmod(RadicalInverse(k - 9, 3) + shift.y(), 1.0) - 1.0};
}

// The point at depth z (left frame) on the ray from `origin` along `direction`.
std::optional<Eigen::Vector3d> AtDepth(const Eigen::Vector3d& origin,
                                       const Eigen::Vector3d& direction, double z) {
  if (direction.z() < 1e-3) return std::nullopt;
  return origin + direction * ((z - origin.z()) / direction.z());
}

Eigen::Vector3d PinholeRay(const CameraModel& camera, const Eigen::Vector2d& px) {
  const Intrinsics& k = camera.intrinsics();
  return {(px.x() - k.cx) / k.fx, (px.y() - k.cy) / k.fy, 1.0};
}

// The middle of the view both cameras share at depth z: halfway between the optical axes.
Eigen::Vector3d SharedMiddle(const Rig& rig, double z) {
  const Eigen::Vector3d left_axis =
      *AtDepth(Eigen::Vector3d::Zero(),
               PinholeRay(rig.left, {rig.left.intrinsics().cx, rig.left.intrinsics().cy}), z);
  const Eigen::Vector3d right_direction =
      rig.right_from_left.rotation().transpose() *
      PinholeRay(rig.right, {rig.right.intrinsics().cx, rig.right.intrinsics().cy});
  const auto right_axis = AtDepth(rig.right_centre_in_left, right_direction, z);
  return right_axis ? Eigen::Vector3d(0.5 * (left_axis + *right_axis)) : left_axis;
}

struct Candidate {
  double distance_m = 0.0;
  Eigen::Vector2d target = Eigen::Vector2d::Zero();
  double reach = 1.0;
  double tilt_rad = 0.0;
  double azimuth_rad = 0.0;
  double spin_rad = 0.0;
};

Pose PlacementPose(const Rig& rig, const Candidate& c) {
  const double z = c.distance_m;
  const Eigen::Vector3d middle = SharedMiddle(rig, z);
  const Intrinsics& k = rig.left.intrinsics();
  const Eigen::Vector2d target_px(k.cx + c.target.x() * 0.5 * rig.left.width(),
                                  k.cy + c.target.y() * 0.5 * rig.left.height());
  const Eigen::Vector3d aimed = PinholeRay(rig.left, target_px) * z;
  const Eigen::Vector3d centre = middle + c.reach * (aimed - middle);
  // Flat: the face towards the middle of the rig, plate x along the camera's x.
  const Eigen::Vector3d towards = (0.5 * rig.right_centre_in_left - centre).normalized();
  const Eigen::Vector3d x0 = (Eigen::Vector3d::UnitX() - towards * towards.x()).normalized();
  const Eigen::Vector3d y0 = towards.cross(x0);
  Eigen::Matrix3d flat;
  flat.col(0) = x0;
  flat.col(1) = y0;
  flat.col(2) = towards;
  const Eigen::Vector3d axis = std::cos(c.azimuth_rad) * x0 + std::sin(c.azimuth_rad) * y0;
  const Eigen::Matrix3d r = Eigen::AngleAxisd(c.tilt_rad, axis).toRotationMatrix() * flat *
                            Eigen::AngleAxisd(c.spin_rad, Eigen::Vector3d::UnitZ());
  return Pose(r, centre);
}

// Distance range of the plate centre (see the header).
void DistanceRange(const Rig& rig, const pattern::PlanarPattern& plate,
                   const StereoCapturePlanOptions& options, double& near_m, double& far_m) {
  const Eigen::Vector2d size = plate.extent_max() - plate.extent_min();
  const double longer = std::max(size.x(), size.y());
  // Shorter image side's field of view per metre of depth.
  const double field_per_m = std::min(rig.left.width() / rig.left.intrinsics().fx,
                                      rig.left.height() / rig.left.intrinsics().fy);
  const double far_fill = longer / (options.min_fill * field_per_m);
  const double near_fill = longer / (options.max_fill * field_per_m);
  if (!rig.defocus) {
    near_m = near_fill;
    far_m = far_fill;
    return;
  }
  const double dof_near =
      std::max(rig.left_options->DepthOfFieldNearM(), rig.right_options->DepthOfFieldNearM());
  const double dof_far =
      std::min(rig.left_options->DepthOfFieldFarM(), rig.right_options->DepthOfFieldFarM());
  near_m = dof_near;
  far_m = std::min(dof_far, far_fill);
  // A plate small everywhere in focus: stay at the near end of the depth of field.
  if (far_m <= near_m) far_m = std::min(dof_far, 1.05 * near_m);
}

// Extent (m) of the line through the shared middle at depth z, along the left camera's x or y,
// that projects inside both images with the margin: what the message of an impossible request
// quotes.
double SharedField(const Rig& rig, double z, int axis, const StereoCapturePlanOptions& options) {
  const Eigen::Vector3d middle = SharedMiddle(rig, z);
  const double half = z * (axis == 0 ? rig.left.width() / rig.left.intrinsics().fx
                                     : rig.left.height() / rig.left.intrinsics().fy);
  const int steps = 400;
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  for (int i = 0; i <= steps; ++i) {
    const double s = -half + 2.0 * half * i / steps;
    Eigen::Vector3d p = middle;
    p[axis] += s;
    bool inside = true;
    for (const auto& [camera, q] :
         {std::pair{&rig.left, p},
          std::pair{&rig.right, Eigen::Vector3d(rig.right_from_left * p)}}) {
      const auto px = camera->Project(q);
      std::string border;
      inside = inside && px &&
               BorderDistance(*camera, *px, border) >= options.image_margin * camera->width();
    }
    if (inside) lo = std::min(lo, s), hi = std::max(hi, s);
  }
  return hi > lo ? hi - lo : 0.0;
}

[[noreturn]] void ThrowCannotSee(const Rig& rig, const pattern::PlanarPattern& plate,
                                 const StereoCapturePlanOptions& options, double near_m,
                                 double far_m, const std::string& last_problem) {
  const Eigen::Vector2d size = plate.extent_max() - plate.extent_min();
  const std::string range = rig.defocus
                                ? " (the depth of field of both cameras, thesis Eq. 12)"
                                : " (where the plate fills " + Fixed(100.0 * options.min_fill, 0) +
                                      "–" + Fixed(100.0 * options.max_fill, 0) + " % of the image)";
  ThrowBadInput("plate '" + plate.name() + "' (" + Fixed(MmFromM(size.x()), 1) + " x " +
                Fixed(MmFromM(size.y()), 1) +
                " mm with its border) cannot be seen whole by both cameras anywhere from " +
                Fixed(MmFromM(near_m), 0) + " to " + Fixed(MmFromM(far_m), 0) + " mm" + range +
                ": at " + Fixed(MmFromM(far_m), 0) + " mm the cameras share a view of about " +
                Fixed(MmFromM(SharedField(rig, far_m, 0, options)), 0) + " x " +
                Fixed(MmFromM(SharedField(rig, far_m, 1, options)), 0) + " mm (" +
                Fixed(100.0 * options.image_margin, 0) + " % border kept free); " + last_problem +
                ". Use a smaller plate, a lens with a wider field of view, or focus the cameras "
                "farther away.");
}

}  // namespace

Eigen::Vector3d SharedViewMiddle(const Scenario& scenario, double depth_m) {
  return SharedMiddle(MakeRig(scenario), depth_m);
}

PlacementVisibility CheckStereoPlacement(const Scenario& scenario,
                                         const pattern::PlanarPattern& plate,
                                         const Pose& left_from_plate,
                                         const StereoCapturePlanOptions& options) {
  const Rig rig = MakeRig(scenario);
  return Check(rig, Outline(plate, options.outline_samples), left_from_plate.WithFrames({}, {}),
               options);
}

StereoCapturePlan PlanStereoCapture(const Scenario& scenario, const pattern::PlanarPattern& plate,
                                    const StereoCapturePlanOptions& options) {
  ThrowIfProblems("stereo capture plan options", options.Validate());
  const Rig rig = MakeRig(scenario);
  const std::vector<Eigen::Vector3d> outline = Outline(plate, options.outline_samples);
  StereoCapturePlan plan;
  DistanceRange(rig, plate, options, plan.near_m, plan.far_m);

  Random rng(MixSeed(options.seed, HashName("stereo capture plan")));
  // Cranley–Patterson shift of the Halton points, so seeds differ in where the plates go.
  const Eigen::Vector2d shift(rng.Uniform(), rng.Uniform());
  const int flat_count =
      static_cast<int>(std::ceil(options.flat_fraction * options.view_count - 1e-9));
  const double middle_distance = 0.5 * (plan.near_m + plan.far_m);
  for (int k = 0; k < options.view_count; ++k) {
    const bool flat = k < flat_count;
    const int index = (flat ? k : k - flat_count) + 1;  // the Halton index within its group
    Candidate drawn;
    drawn.target = Target(index, shift, rng);
    drawn.tilt_rad =
        flat ? 0.0 : RadFromDeg(rng.Uniform(options.min_tilt_deg, options.max_tilt_deg));
    drawn.azimuth_rad = rng.Uniform(0.0, 2.0 * kPi);
    drawn.spin_rad = RadFromDeg(rng.Uniform(-180.0, 180.0));
    drawn.distance_m = rng.Uniform(plan.near_m, plan.far_m);

    std::optional<PlannedPlacement> accepted;
    int rejected = 0;
    std::string last_problem;
    const double tilt_scales[] = {1.0, 0.75, 0.5, 0.25, 0.0};
    const double reaches[] = {1.0, 0.85, 0.7, 0.55, 0.4, 0.25, 0.1, 0.0};
    for (const double tilt_scale : tilt_scales) {
      if (flat && tilt_scale != 0.0) continue;
      for (const double distance : {drawn.distance_m, middle_distance}) {
        // The drawn spin, turned by 90°, then the plate's sides along the image's (a long
        // board may only fit that way).
        const double square = 0.5 * kPi * std::round(drawn.spin_rad / (0.5 * kPi));
        for (const double spin :
             {drawn.spin_rad, drawn.spin_rad + 0.5 * kPi, square, square + 0.5 * kPi}) {
          Candidate c = drawn;
          c.tilt_rad = drawn.tilt_rad * tilt_scale;
          c.distance_m = distance;
          c.spin_rad = spin;
          const auto try_reach = [&](double reach) {
            c.reach = reach;
            const Pose pose = PlacementPose(rig, c);
            PlacementVisibility visibility = Check(rig, outline, pose, options);
            if (!visibility.visible) {
              ++rejected;
              last_problem = visibility.problem;
              return false;
            }
            PlannedPlacement p;
            p.left_from_plate = pose;
            p.flat = flat;
            p.distance_m = distance;
            p.tilt_deg = DegFromRad(c.tilt_rad);
            p.spin_deg = DegFromRad(std::remainder(spin, 2.0 * kPi));
            p.target = c.target;
            p.reach = reach;
            p.visibility = std::move(visibility);
            accepted = std::move(p);
            return true;
          };
          for (std::size_t r = 0; r < std::size(reaches); ++r) {
            if (!try_reach(reaches[r])) continue;
            // Push back out towards the target between the last step that failed and this one.
            double seen = reaches[r];
            double unseen = r > 0 ? reaches[r - 1] : seen;
            PlannedPlacement best = *accepted;
            for (int i = 0; i < 4 && unseen > seen; ++i) {
              const double middle = 0.5 * (seen + unseen);
              if (try_reach(middle)) {
                seen = middle;
                best = *accepted;
              } else {
                unseen = middle;
              }
            }
            accepted = std::move(best);
            accepted->replaced = rejected;
            break;
          }
          if (accepted) break;
        }
        if (accepted) break;
      }
      if (accepted) break;
    }
    if (!accepted) {
      ThrowCannotSee(rig, plate, options, plan.near_m, plan.far_m,
                     "flat in the middle of the shared view: " + last_problem);
    }
    plan.replaced += accepted->replaced;
    plan.placements.push_back(std::move(*accepted));
  }
  double min_tilt = std::numeric_limits<double>::infinity();
  double max_tilt = 0.0;
  for (const PlannedPlacement& p : plan.placements) {
    if (p.flat) continue;
    min_tilt = std::min(min_tilt, p.tilt_deg);
    max_tilt = std::max(max_tilt, p.tilt_deg);
  }
  const int tilted = options.view_count - flat_count;
  plan.summary = std::to_string(options.view_count) + " placements of '" + plate.name() + "' (" +
                 std::to_string(flat_count) + " flat, " + std::to_string(tilted) + " tilted" +
                 (tilted > 0 ? " " + Fixed(min_tilt, 0) + "–" + Fixed(max_tilt, 0) + "°" : "") +
                 ") at " + Fixed(MmFromM(plan.near_m), 0) + "–" + Fixed(MmFromM(plan.far_m), 0) +
                 " mm, each seen whole by both cameras; " + std::to_string(plan.replaced) +
                 " candidate placements a camera could not see whole were replaced";
  return plan;
}

}  // namespace waymark::sim

// SPDX-License-Identifier: GPL-3.0-or-later
#include "tests/experiments/line2d_baseline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <opencv2/rgbd/linemod.hpp>

#include "engine/core/errors.h"
#include "engine/core/units.h"
#include "engine/sim/renderer.h"
#include "engine/sim/scene.h"

namespace waymark::experiments {
namespace {

constexpr int kPad = 16;  // linemod needs sizes divisible by the coarsest T (8) of 2 levels

cv::Mat PadToMultiple(const cv::Mat& image) {
  const int w = (image.cols + kPad - 1) / kPad * kPad;
  const int h = (image.rows + kPad - 1) / kPad * kPad;
  if (w == image.cols && h == image.rows) return image;
  cv::Mat padded;
  cv::copyMakeBorder(image, padded, 0, h - image.rows, 0, w - image.cols, cv::BORDER_CONSTANT,
                     cv::Scalar::all(0));
  return padded;
}

// camera_from_object of a camera at (latitude, longitude, distance) looking at the origin,
// roll 0 (x_cam along the east direction's image, see the header's convention).
Pose LookAtOrigin(double latitude_rad, double longitude_rad, double distance_m) {
  const Eigen::Vector3d p =
      distance_m * Eigen::Vector3d(std::cos(latitude_rad) * std::cos(longitude_rad),
                                   std::cos(latitude_rad) * std::sin(longitude_rad),
                                   std::sin(latitude_rad));
  const Eigen::Vector3d z = -p.normalized();
  const Eigen::Vector3d east(-std::sin(longitude_rad), std::cos(longitude_rad), 0.0);
  const Eigen::Vector3d x = z.cross(east).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r.row(0) = x.transpose();
  r.row(1) = y.transpose();
  r.row(2) = z.transpose();
  return Pose(r, -r * p);
}

Eigen::Matrix3d RotZ(double angle_rad) {
  return Eigen::AngleAxisd(angle_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

std::vector<double> Samples(double lo, double hi, double step) {
  std::vector<double> values;
  const int n = std::max(1, static_cast<int>(std::ceil((hi - lo) / step - 1e-9)));
  for (int i = 0; i < n; ++i) values.push_back(lo + (hi - lo) * (i + 0.5) / n);
  return values;
}

}  // namespace

struct Line2dDetector::Impl {
  cv::Ptr<cv::linemod::Detector> detector;
  struct TemplateInfo {
    Pose camera_from_object;           // origin on the optical axis
    Eigen::Vector2d origin_offset_px;  // origin pixel minus the template's bounding-box corner
  };
  std::vector<TemplateInfo> infos;  // by template id
  CameraModel camera;
  Line2dOptions options;
};

Line2dDetector::Line2dDetector(const cad::Mesh& cad_mesh, const CameraModel& camera,
                               const detection::PoseRange& range, const sim::Scenario& scenario,
                               const Line2dOptions& options)
    : impl_(std::make_unique<Impl>()) {
  const auto start = std::chrono::steady_clock::now();
  impl_->camera = camera;
  impl_->options = options;
  std::vector<cv::Ptr<cv::linemod::Modality>> modalities = {
      cv::makePtr<cv::linemod::ColorGradient>(10.0f, options.num_features, 55.0f)};
  impl_->detector = cv::makePtr<cv::linemod::Detector>(modalities, std::vector<int>{4, 8});

  // The CAD mesh alone, lit from the camera side, black background.
  sim::Scene scene;
  sim::ScenePart part;
  part.name = "cad";
  part.real_mesh = std::make_shared<const cad::Mesh>(cad_mesh);
  part.cad_mesh = part.real_mesh;
  part.reflectance = 0.7;
  scene.parts.push_back(part);
  scene.ambient = 0.15;
  sim::RenderOptions render = scenario.render;
  render.defocus = false;
  render.shadows = false;

  // Crop camera: the calibrated focal lengths, principal point at the centre, no distortion;
  // large enough for the part at the nearest distance in any roll.
  double radius_m = 0.0;
  for (const auto& v : cad_mesh.vertices()) radius_m = std::max(radius_m, v.norm());
  const double f = std::max(camera.intrinsics().fx, camera.intrinsics().fy);
  const int half =
      static_cast<int>(std::ceil(f * radius_m / (range.distance_min_m - radius_m))) + 8;
  const int size = (2 * half + kPad - 1) / kPad * kPad;
  Intrinsics k;
  k.fx = camera.intrinsics().fx;
  k.fy = camera.intrinsics().fy;
  k.cx = 0.5 * (size - 1);
  k.cy = 0.5 * (size - 1);
  const CameraModel crop(size, size, k);

  std::vector<double> latitudes;
  for (double lat = range.latitude_max_deg; lat >= range.latitude_min_deg - 1e-9;
       lat -= options.latitude_step_deg) {
    latitudes.push_back(lat);
  }
  std::vector<double> distances;
  for (int i = 0; i < options.distances; ++i) {
    distances.push_back(range.distance_min_m + (range.distance_max_m - range.distance_min_m) *
                                                   (i + 0.5) / options.distances);
  }
  int views = 0;
  for (const double lat : latitudes) {
    const double ring =
        (range.longitude_max_deg - range.longitude_min_deg) * std::cos(RadFromDeg(lat));
    std::vector<double> longitudes =
        ring < options.longitude_step_deg
            ? std::vector<double>{0.5 * (range.longitude_min_deg + range.longitude_max_deg)}
            : Samples(range.longitude_min_deg, range.longitude_max_deg,
                      options.longitude_step_deg / std::max(0.05, std::cos(RadFromDeg(lat))));
    for (const double lon : longitudes) {
      for (const double distance : distances) {
        const Pose camera_from_object = LookAtOrigin(RadFromDeg(lat), RadFromDeg(lon), distance);
        const Pose object_from_camera = camera_from_object.inverse();
        scene.lights.clear();
        sim::LightOptions light;
        light.direction =
            (object_from_camera.translation().normalized() + Eigen::Vector3d(0.2, -0.1, 0.3))
                .normalized();
        light.intensity = 0.9;
        scene.lights.push_back(light);
        const sim::Renderer renderer(scene, render);
        const sim::RadianceImage radiance = renderer.RenderRadiance(crop, object_from_camera);
        cv::Mat gray(size, size, CV_8UC1), mask(size, size, CV_8UC1);
        for (int y = 0; y < size; ++y) {
          for (int x = 0; x < size; ++x) {
            const std::size_t i = static_cast<std::size_t>(y) * size + x;
            gray.at<std::uint8_t>(y, x) =
                static_cast<std::uint8_t>(std::clamp(radiance.radiance[i] * 255.0f, 0.0f, 255.0f));
            mask.at<std::uint8_t>(y, x) = radiance.depth_m[i] > 0.0f ? 255 : 0;
          }
        }
        ++views;
        for (double roll = range.roll_min_deg; roll < range.roll_max_deg - 1e-9;
             roll += options.roll_step_deg) {
          // Image rotation by +roll about the principal point = camera rotation Rz(roll) about
          // its optical axis: a pixel offset d goes to Rz(roll) d; OpenCV's angle is the other
          // way round (counter-clockwise on screen with y down).
          const cv::Mat m = cv::getRotationMatrix2D(
              cv::Point2f(static_cast<float>(k.cx), static_cast<float>(k.cy)), -roll, 1.0);
          cv::Mat g, msk, bgr;
          cv::warpAffine(gray, g, m, gray.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
          cv::warpAffine(mask, msk, m, mask.size(), cv::INTER_NEAREST, cv::BORDER_CONSTANT, 0);
          cv::cvtColor(g, bgr, cv::COLOR_GRAY2BGR);
          cv::Rect box;
          const int id = impl_->detector->addTemplate({bgr}, "part", msk, &box);
          if (id < 0) continue;
          Impl::TemplateInfo info;
          info.camera_from_object =
              Pose(RotZ(RadFromDeg(roll)), Eigen::Vector3d::Zero()) * camera_from_object;
          info.origin_offset_px = Eigen::Vector2d(k.cx - box.x, k.cy - box.y);
          if (static_cast<int>(impl_->infos.size()) <= id) impl_->infos.resize(id + 1);
          impl_->infos[static_cast<std::size_t>(id)] = info;
        }
      }
    }
  }
  Require(views > 0 && !impl_->infos.empty(), "LINE-2D: no template was trained");
  training_seconds_ =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

Line2dDetector::~Line2dDetector() = default;

int Line2dDetector::templates() const { return impl_->detector->numTemplates(); }

std::optional<Line2dMatch> Line2dDetector::Detect(const Image8& image) const {
  const auto start = std::chrono::steady_clock::now();
  const cv::Mat gray(image.height, image.width, CV_8UC1,
                     const_cast<std::uint8_t*>(image.pixels.data()));
  cv::Mat bgr;
  cv::cvtColor(gray, bgr, cv::COLOR_GRAY2BGR);
  bgr = PadToMultiple(bgr);
  std::vector<cv::linemod::Match> matches;
  impl_->detector->match({bgr}, static_cast<float>(impl_->options.min_similarity), matches);
  if (matches.empty()) return std::nullopt;
  const cv::linemod::Match& best = matches.front();  // sorted by similarity
  const auto& info = impl_->infos.at(static_cast<std::size_t>(best.template_id));
  const Eigen::Vector2d origin_px = Eigen::Vector2d(best.x, best.y) + info.origin_offset_px;
  const auto unprojected = impl_->camera.Unproject(origin_px);
  if (!unprojected) return std::nullopt;
  const Eigen::Vector3d ray = unprojected->normalized();
  const Eigen::Matrix3d q =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), ray).toRotationMatrix();
  Line2dMatch match;
  match.camera_from_object = Pose(q, Eigen::Vector3d::Zero()) * info.camera_from_object;
  match.similarity = best.similarity;
  match.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return match;
}

}  // namespace waymark::experiments

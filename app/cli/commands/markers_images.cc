// SPDX-License-Identifier: GPL-3.0-or-later
// `waymark-cli markers detect --images DIR [--type T[,T...]] [--size-mm S[,TYPE=S...]] [--ids ..]
//                             [--calibration RIG.json] [--json]`
// Detection in every image of a directory, for looking at what the detectors see in a set of
// pictures: per image the markers found (type, id, quality, raw pixel positions of the layout
// points). With a stereo calibration the directory is a capture directory (docs/capture.md) and
// each left/right pair also gives the stereo poses (markers::DetectStereo).

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <ostream>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "app/cli/cli_output.h"
#include "app/cli/commands/markers_commands.h"
#include "engine/calibration/calibration_io.h"
#include "engine/calibration/capture.h"
#include "engine/camera/image_io.h"
#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/markers/detector_factory.h"
#include "engine/markers/marker_sheet.h"

namespace waymark::cli {
namespace {

using Json = nlohmann::json;

// The types tried without --type: every printed kind once (ARTM-M and ARTM-B read the same
// printed marker; the binocular one stands for both).
std::vector<markers::MarkerType> DefaultTypes() {
  std::vector<markers::MarkerType> types;
  for (const markers::MarkerType t : markers::AllMarkerTypes()) {
    if (t != markers::MarkerType::kArtmMono) types.push_back(t);
  }
  return types;
}

std::vector<markers::MarkerType> TypesArg(const ParsedArgs& args) {
  const auto text = args.Value("type");
  if (!text) return DefaultTypes();
  std::vector<markers::MarkerType> types;
  std::stringstream in(*text);
  std::string name;
  while (std::getline(in, name, ',')) {
    const auto type = markers::ParseMarkerType(name);
    if (!type) {
      ThrowBadInput("--type: unknown marker type '" + name + "' (one of " + MarkerTypeNames() +
                    ", or several separated by commas)");
    }
    if (std::find(types.begin(), types.end(), *type) == types.end()) types.push_back(*type);
  }
  if (types.empty())
    ThrowBadInput("--type: no marker type given (one of " + MarkerTypeNames() + ")");
  return types;
}

// --size-mm for several types: "50" (every type), "50,qrcm=80" (qrcm 80 mm, the others 50),
// "apriltag=40,aruco=50" (the types not named keep the 60 mm default).
struct MarkerSizes {
  double default_mm = 60.0;
  std::map<markers::MarkerType, double> by_type;
  double For(markers::MarkerType type) const {
    const auto it = by_type.find(type);
    return it == by_type.end() ? default_mm : it->second;
  }
};

double PositiveMm(const std::string& text, const std::string& entry) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (text.empty() || used != text.size() || !(v > 0.0)) {
    ThrowBadInput("--size-mm: must be a number > 0 or TYPE=MM entries (\"50,qrcm=80\"), got '" +
                  entry + "'");
  }
  return v;
}

MarkerSizes SizesArg(const ParsedArgs& args) {
  MarkerSizes sizes;
  const auto text = args.Value("size-mm");
  if (!text) return sizes;
  std::stringstream in(*text);
  std::string entry;
  bool any = false;
  while (std::getline(in, entry, ',')) {
    any = true;
    const auto eq = entry.find('=');
    if (eq == std::string::npos) {
      sizes.default_mm = PositiveMm(entry, entry);
      continue;
    }
    const std::string name = entry.substr(0, eq);
    const auto type = markers::ParseMarkerType(name);
    if (!type) {
      ThrowBadInput("--size-mm: unknown marker type '" + name + "' in '" + entry + "' (one of " +
                    MarkerTypeNames() + ")");
    }
    sizes.by_type[*type] = PositiveMm(entry.substr(eq + 1), entry);
  }
  if (!any) PositiveMm("", *text);
  return sizes;
}

// Without --type, --ids keeps the types that have all those ids ("--ids 1-3" cannot be FPM,
// whose ids start at 5); the others are left out with a note. None left is bad input.
std::vector<markers::MarkerType> TypesWithIds(const std::vector<markers::MarkerType>& types,
                                              const std::vector<int>& ids,
                                              CommandContext& context) {
  std::vector<markers::MarkerType> kept;
  std::vector<std::string> problems;
  for (const markers::MarkerType type : types) {
    markers::DetectorRequest request;
    request.type = type;
    request.ids = ids;
    const std::vector<std::string> why = request.Validate();
    if (why.empty()) {
      kept.push_back(type);
      continue;
    }
    context.err << "not searching for " << markers::MarkerTypeName(type) << ": " << why.front()
                << "\n";
    problems.push_back(why.front());
  }
  if (kept.empty()) ThrowIfProblems("markers detect", problems);
  return kept;
}

bool IsImageFile(const std::filesystem::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  static const std::set<std::string> kExtensions = {".png", ".jpg",  ".jpeg", ".bmp",
                                                    ".tif", ".tiff", ".pgm",  ".ppm"};
  return kExtensions.count(ext) != 0;
}

// Every image file directly in `directory`, sorted by name.
std::vector<std::filesystem::path> ImagesIn(const std::filesystem::path& directory) {
  std::error_code error;
  if (!std::filesystem::exists(directory, error)) {
    ThrowBadInput("--images: directory '" + directory.string() + "' does not exist");
  }
  if (!std::filesystem::is_directory(directory, error)) {
    ThrowBadInput("--images: '" + directory.string() + "' is not a directory");
  }
  std::vector<std::filesystem::path> images;
  for (const auto& entry : std::filesystem::directory_iterator(directory, error)) {
    if (entry.is_regular_file() && IsImageFile(entry.path())) images.push_back(entry.path());
  }
  std::sort(images.begin(), images.end());
  if (images.empty()) {
    ThrowBadInput("--images: no image files (png, jpg, bmp, tif, pgm) in '" + directory.string() +
                  "'");
  }
  return images;
}

// One detector per type and image width (the detectors' pixel limits scale with the width).
class Detectors {
 public:
  Detectors(std::vector<markers::MarkerType> types, MarkerSizes sizes, std::vector<int> ids)
      : types_(std::move(types)), sizes_(std::move(sizes)), ids_(std::move(ids)) {
    // Every problem of every type's request before any image is read.
    std::vector<std::string> problems;
    for (const markers::MarkerType type : types_) {
      for (const std::string& p : Request(type, 2560).Validate()) {
        if (std::find(problems.begin(), problems.end(), p) == problems.end()) problems.push_back(p);
      }
    }
    ThrowIfProblems("markers detect", problems);
  }

  const std::vector<markers::MarkerType>& types() const { return types_; }
  double SizeMm(markers::MarkerType type) const { return sizes_.For(type); }

  const markers::MarkerDetector& Get(markers::MarkerType type, int width_px) {
    auto& slot = detectors_[{type, width_px}];
    if (!slot) {
      markers::DetectorResult made = markers::MakeDetector(Request(type, width_px));
      if (!made.detector) ThrowBadInput(made.failure);
      slot = std::move(made.detector);
    }
    return *slot;
  }

 private:
  markers::DetectorRequest Request(markers::MarkerType type, int width_px) const {
    markers::DetectorRequest r;
    r.type = type;
    r.size_mm = sizes_.For(type);
    r.ids = ids_;
    r.image_width_px = width_px;
    return r;
  }

  std::vector<markers::MarkerType> types_;
  MarkerSizes sizes_;
  std::vector<int> ids_;
  std::map<std::pair<markers::MarkerType, int>, std::unique_ptr<markers::MarkerDetector>>
      detectors_;
};

// A camera for detectors that want one when no calibration is given: a distortion-free pinhole
// with the principal point in the middle (the detectors use it only to undistort feature
// coordinates, which it leaves as they are).
CameraModel PinholeFor(const Image8& image) {
  Intrinsics k;
  k.fx = k.fy = std::max(image.width, image.height);
  k.cx = (image.width - 1) / 2.0;
  k.cy = (image.height - 1) / 2.0;
  return CameraModel(image.width, image.height, k, Distortion{});
}

Json DetectionJson(const markers::Detection2d& d, const markers::MarkerLayout& layout) {
  Json points = Json::array();
  for (std::size_t k = 0; k < d.points_px.size(); ++k) {
    Json p;
    p["name"] = k < layout.points.size() ? layout.points[k].name : std::to_string(k);
    if (d.points_px[k]) {
      p["u"] = d.points_px[k]->x();
      p["v"] = d.points_px[k]->y();
    } else {
      p["u"] = nullptr;  // not located
      p["v"] = nullptr;
    }
    points.push_back(std::move(p));
  }
  return {{"type", std::string(markers::MarkerTypeName(d.type))},
          {"id", d.id},
          {"quality", d.confidence},
          {"points", std::move(points)}};
}

// "apriltag 17, quality 0.85: corner_0 (412.31, 300.12), ..., ref not located"
std::string DetectionText(const markers::Detection2d& d, const markers::MarkerLayout& layout) {
  std::vector<std::string> points;
  for (std::size_t k = 0; k < d.points_px.size(); ++k) {
    const std::string name = k < layout.points.size() ? layout.points[k].name : std::to_string(k);
    points.push_back(d.points_px[k] ? name + " (" + Fixed(d.points_px[k]->x(), 2) + ", " +
                                          Fixed(d.points_px[k]->y(), 2) + ")"
                                    : name + " not located");
  }
  return std::string(markers::MarkerTypeName(d.type)) + " " + std::to_string(d.id) + ", quality " +
         Fixed(d.confidence, 2) + ": " + Join(points, ", ");
}

Json TypedRejectedJson(markers::MarkerType type,
                       const std::vector<markers::RejectedCandidate>& rejected) {
  Json list = RejectedJson(rejected);
  for (auto& r : list) r["type"] = std::string(markers::MarkerTypeName(type));
  return list;
}

// The markers of every type found in one image, in type order.
struct ImageResult {
  Json markers = Json::array();
  Json rejected = Json::array();
  std::vector<std::string> lines;  // one per marker
  int count = 0;
};

void AddImageDetections(markers::MarkerType type, const markers::MarkerDetector& detector,
                        const markers::ImageDetections& found, ImageResult& result) {
  for (const markers::Detection2d& d : found.markers) {
    const markers::MarkerLayout layout = detector.Layout(d.id);
    result.markers.push_back(DetectionJson(d, layout));
    result.lines.push_back(DetectionText(d, layout));
    ++result.count;
  }
  for (auto& r : TypedRejectedJson(type, found.rejected)) result.rejected.push_back(std::move(r));
}

std::string Plural(int n, const std::string& one, const std::string& many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

std::string TypesText(const std::vector<markers::MarkerType>& types) {
  std::vector<std::string> names;
  for (const auto t : types) names.emplace_back(markers::MarkerTypeName(t));
  return Join(names, ", ");
}

// Monocular: every image of the directory on its own.
int RunMono(const std::filesystem::path& directory, Detectors& detectors, bool json, Json& root,
            CommandContext& context) {
  const std::vector<std::filesystem::path> files = ImagesIn(directory);
  StderrProgress progress(context.err);
  int total = 0;
  root["images"] = Json::array();
  for (std::size_t i = 0; i < files.size(); ++i) {
    progress.Report(static_cast<double>(i) / files.size(), "detecting markers");
    const Image8 image = LoadGreyImage(files[i]);
    const CameraModel camera = PinholeFor(image);
    ImageResult result;
    for (const markers::MarkerType type : detectors.types()) {
      const markers::MarkerDetector& detector = detectors.Get(type, image.width);
      AddImageDetections(type, detector, detector.Detect(image, camera), result);
    }
    total += result.count;
    const std::string name = files[i].filename().string();
    root["images"].push_back({{"file", name},
                              {"width_px", image.width},
                              {"height_px", image.height},
                              {"markers", result.markers},
                              {"rejected", result.rejected}});
    if (!json) {
      context.out << name << ": " << Plural(result.count, "marker", "markers") << "\n";
      for (const auto& line : result.lines) context.out << "  " << line << "\n";
    }
  }
  progress.Finish();
  root["summary"] = {{"images", files.size()}, {"markers", total}};
  if (json) {
    context.out << root.dump(2) << "\n";
  } else {
    context.out << Plural(total, "marker", "markers") << " in "
                << Plural(static_cast<int>(files.size()), "image", "images") << "\n";
  }
  if (total == 0) {
    context.err << "no marker (" << TypesText(detectors.types()) << ") found in any of the "
                << files.size() << " images of " << directory.string()
                << ". Check --type and --size-mm, or look at the rejected candidates (--json).\n";
    return kExitFailure;
  }
  return kExitOk;
}

// Stereo: the capture's left/right pairs with the calibration's rig.
int RunStereo(const std::filesystem::path& directory, const std::filesystem::path& calibration,
              Detectors& detectors, bool json, Json& root, CommandContext& context) {
  if (!std::filesystem::exists(calibration)) {
    ThrowBadInput("--calibration: file '" + calibration.string() +
                  "' does not exist (a stereo calibration file, as `waymark-cli calibrate stereo "
                  "--out` writes it)");
  }
  const calibration::StereoCalibrationFile calib = calibration::LoadStereoCalibration(calibration);
  if (!std::filesystem::exists(directory / calibration::kCaptureManifestName)) {
    ThrowBadInput("--images: '" + directory.string() + "' has no " +
                  calibration::kCaptureManifestName +
                  "; with --calibration the directory must be a capture directory listing "
                  "left/right pairs (docs/capture.md, as `waymark-cli sim capture` writes it)");
  }
  const calibration::CaptureManifest manifest = calibration::LoadCaptureManifest(directory);
  const ImageFileSize size =
      calibration::CheckCaptureImageSizes(directory, manifest, calibration::CaptureCameras::kBoth);
  const CameraModel& left_camera = calib.rig.left();
  if (size.width != left_camera.width() || size.height != left_camera.height()) {
    ThrowBadInput(directory.string() + ": the images are " + std::to_string(size.width) + " x " +
                  std::to_string(size.height) + ", but " + calibration.string() +
                  " calibrates cameras of " + std::to_string(left_camera.width()) + " x " +
                  std::to_string(left_camera.height()) +
                  "; give the calibration of the cameras that took these images");
  }
  root["calibration"] = calibration.string();
  root["views"] = Json::array();
  StderrProgress progress(context.err);
  int total = 0;
  int poses = 0;
  for (std::size_t i = 0; i < manifest.views.size(); ++i) {
    progress.Report(static_cast<double>(i) / manifest.views.size(), "detecting markers");
    const calibration::CaptureView& view = manifest.views[i];
    FramePair frames;
    frames.left = LoadGreyImage(directory / view.left);
    frames.right = LoadGreyImage(directory / view.right);
    ImageResult left, right;
    Json view_poses = Json::array();
    Json stereo_rejected = Json::array();
    std::vector<std::string> pose_lines, not_posed;
    for (const markers::MarkerType type : detectors.types()) {
      const markers::MarkerDetector& detector = detectors.Get(type, frames.left.width);
      const markers::StereoDetections d = markers::DetectStereo(detector, frames, calib.rig);
      AddImageDetections(type, detector, d.left, left);
      AddImageDetections(type, detector, d.right, right);
      for (const markers::MarkerPose3d& m : d.markers) {
        view_poses.push_back(MarkerPoseJson(m));
        const Vector6d p = m.camera_from_marker.ToXyzMmEulerDeg();
        pose_lines.push_back(
            std::string(markers::MarkerTypeName(m.type)) + " " + std::to_string(m.id) +
            ": camera_from_marker xyz_mm [" + Fixed(p[0], 2) + ", " + Fixed(p[1], 2) + ", " +
            Fixed(p[2], 2) + "] abg_deg [" + Fixed(p[3], 2) + ", " + Fixed(p[4], 2) + ", " +
            Fixed(p[5], 2) + "], fit " + Fixed(MmFromM(m.fit_rms_m), 3) + " mm RMS");
      }
      for (auto& r : TypedRejectedJson(type, d.rejected)) stereo_rejected.push_back(std::move(r));
      for (const auto& r : d.rejected) {
        not_posed.push_back(std::string(markers::MarkerTypeName(type)) + ": " + r.reason);
      }
    }
    total += left.count + right.count;
    poses += static_cast<int>(view_poses.size());
    root["views"].push_back({{"index", i},
                             {"left", view.left},
                             {"right", view.right},
                             {"poses", view_poses},
                             {"left_markers", left.markers},
                             {"right_markers", right.markers},
                             {"rejected_left", left.rejected},
                             {"rejected_right", right.rejected},
                             {"rejected_stereo", stereo_rejected}});
    if (!json) {
      context.out << "view " << i << " (" << view.left << ", " << view.right
                  << "): " << Plural(static_cast<int>(view_poses.size()), "pose", "poses") << ", "
                  << Plural(left.count, "marker", "markers") << " left, "
                  << Plural(right.count, "marker", "markers") << " right\n";
      for (const auto& line : pose_lines) context.out << "  " << line << "\n";
      for (const auto& line : left.lines) context.out << "  left  " << line << "\n";
      for (const auto& line : right.lines) context.out << "  right " << line << "\n";
      for (const auto& line : not_posed) context.out << "  no pose: " << line << "\n";
    }
  }
  progress.Finish();
  root["summary"] = {{"views", manifest.views.size()}, {"markers", total}, {"poses", poses}};
  if (json) {
    context.out << root.dump(2) << "\n";
  } else {
    context.out << Plural(poses, "pose", "poses") << " and " << Plural(total, "marker", "markers")
                << " in " << Plural(static_cast<int>(manifest.views.size()), "view", "views")
                << "\n";
  }
  if (total == 0) {
    context.err << "no marker (" << TypesText(detectors.types()) << ") found in any of the "
                << manifest.views.size() << " pairs of " << directory.string()
                << ". Check --type and --size-mm, or look at the rejected candidates (--json).\n";
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace

int RunDetectImages(const ParsedArgs& args, CommandContext& context) {
  for (const char* option : {"image", "left", "right", "calib"}) {
    if (args.Has(option)) {
      ThrowBadInput(std::string("--images cannot be combined with --") + option +
                    (std::string(option) == "calib"
                         ? " (the rig of the --images form is --calibration RIG.json)"
                         : " (give a directory, or one image or pair without --images)"));
    }
  }
  std::vector<int> ids;
  if (const auto text = args.Value("ids")) ids = markers::ParseIdList(*text);
  std::vector<markers::MarkerType> types = TypesArg(args);
  if (!args.Has("type") && !ids.empty()) types = TypesWithIds(types, ids, context);
  Detectors detectors(types, SizesArg(args), ids);
  const std::filesystem::path directory = args.Required("images");
  const bool json = args.Has("json");
  Json root;
  root["directory"] = directory.string();
  root["types"] = Json::array();
  root["size_mm"] = Json::object();
  for (const auto t : detectors.types()) {
    root["types"].push_back(markers::MarkerTypeName(t));
    root["size_mm"][std::string(markers::MarkerTypeName(t))] = detectors.SizeMm(t);
  }
  if (const auto calibration = args.Value("calibration")) {
    return RunStereo(directory, *calibration, detectors, json, root, context);
  }
  return RunMono(directory, detectors, json, root, context);
}

}  // namespace waymark::cli

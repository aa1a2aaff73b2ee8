// SPDX-License-Identifier: GPL-3.0-or-later
// `waymark-cli markers`: marker sheets and marker detection.
//   markers sheet  --type T --ids 5-8 [--size-mm 60] --out sheet.svg|sheet.pdf
//   markers detect --type T --left L.png --right R.png --calib calib.json [--size-mm 60] [--ids ..]
//   markers detect --type T --image I.png --calib calib.json (monocular, left camera)
//   markers detect --images DIR [--type T,..] [--size-mm S,T=S..] [--calibration RIG.json] [--json]
//     (markers_images.cc)

#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "app/cli/args.h"
#include "app/cli/command.h"
#include "app/cli/commands/markers_commands.h"
#include "engine/calibration/calibration_io.h"
#include "engine/camera/image_io.h"
#include "engine/core/errors.h"
#include "engine/core/text.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/markers/detector_factory.h"
#include "engine/markers/marker_sheet.h"
#include "engine/markers/sheet_pdf.h"
#include "engine/markers/stereo_pose.h"

namespace waymark::cli {
using namespace waymark::calibration;  // the calibration vocabulary, used throughout

// "artm-m, artm-b, qrcm, fpm, apriltag, aruco": every type, from the one list of them.
std::string MarkerTypeNames() {
  std::vector<std::string> names;
  for (const auto t : markers::AllMarkerTypes()) names.emplace_back(markers::MarkerTypeName(t));
  return Join(names, ", ");
}

double MarkerSizeArg(const ParsedArgs& args) {
  const std::string text = args.Value("size-mm").value_or("60");
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !(v > 0.0))
    ThrowBadInput("--size-mm: must be a number > 0, got '" + text + "'");
  return v;
}

nlohmann::json MarkerPoseJson(const markers::MarkerPose3d& m) {
  const Vector6d p = m.camera_from_marker.ToXyzMmEulerDeg();
  nlohmann::json j;
  j["id"] = m.id;
  j["type"] = std::string(markers::MarkerTypeName(m.type));
  j["camera_from_marker_xyz_mm_abg_deg"] = {p[0], p[1], p[2], p[3], p[4], p[5]};
  j["fit_rms_mm"] = MmFromM(m.fit_rms_m);
  j["reprojection_rms_px"] = m.reprojection_rms_px;
  return j;
}

nlohmann::json RejectedJson(const std::vector<markers::RejectedCandidate>& rejected) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& r : rejected)
    a.push_back({{"u", r.position_px.x()}, {"v", r.position_px.y()}, {"reason", r.reason}});
  return a;
}

namespace {

markers::MarkerType TypeArg(const ParsedArgs& args) {
  const std::string name = args.Required("type");
  const auto type = markers::ParseMarkerType(name);
  if (!type) {
    ThrowBadInput("--type: unknown marker type '" + name + "' (one of " + MarkerTypeNames() + ")");
  }
  return *type;
}

int RunSheet(const ParsedArgs& args, CommandContext& context) {
  markers::MarkerSheetOptions o;
  o.type = TypeArg(args);
  o.ids = markers::ParseIdList(args.Required("ids"));
  o.size_mm = MarkerSizeArg(args);
  const std::filesystem::path out = args.Required("out");
  if (out.extension() != ".svg" && out.extension() != ".pdf") {
    ThrowBadInput("--out: '" + out.string() + "' must end in .svg or .pdf");
  }
  const std::vector<markers::SheetPage> pages = markers::BuildMarkerSheet(o);
  if (out.extension() == ".pdf") {
    std::ofstream file(out, std::ios::binary);
    file << markers::SheetPdf(pages);
    if (!file)
      throw EnvironmentError(EnvironmentKind::kFileSystem, "cannot write '" + out.string() + "'");
    std::size_t count = 0;
    for (const auto& page : pages) count += page.markers.size();
    context.out << "wrote " << out.string() << " (" << pages.size()
                << (pages.size() == 1 ? " page, " : " pages, ") << count << " markers)\n";
    return kExitOk;
  }
  for (std::size_t k = 0; k < pages.size(); ++k) {
    std::filesystem::path path = out;
    if (k > 0) path.replace_filename(out.stem().string() + "-" + std::to_string(k + 1) + ".svg");
    std::ofstream file(path);
    file << markers::SheetPageSvg(pages[k]);
    if (!file)
      throw EnvironmentError(EnvironmentKind::kFileSystem, "cannot write '" + path.string() + "'");
    context.out << "wrote " << path.string() << " (" << pages[k].markers.size() << " markers)\n";
  }
  return kExitOk;
}

// The detector request of the options; its problems (ids outside the type's range) are
// reported before any file is read.
markers::DetectorRequest Request(const ParsedArgs& args) {
  markers::DetectorRequest request;
  request.type = TypeArg(args);
  request.size_mm = MarkerSizeArg(args);
  if (const auto ids = args.Value("ids")) request.ids = markers::ParseIdList(*ids);
  ThrowIfProblems("markers detect", request.Validate());
  return request;
}

// The detector for images `image_width_px` wide (its pixel limits scale with the width).
std::unique_ptr<markers::MarkerDetector> Detector(markers::DetectorRequest request,
                                                  int image_width_px) {
  request.image_width_px = image_width_px;
  markers::DetectorResult made = markers::MakeDetector(request);
  if (!made.detector) ThrowBadInput(made.failure);
  return std::move(made.detector);
}

int RunDetect(const ParsedArgs& args, CommandContext& context) {
  if (args.Has("images")) return RunDetectImages(args, context);
  for (const char* option : {"calibration", "json"}) {
    if (args.Has(option)) {
      ThrowBadInput(std::string("--") + option +
                    " belongs to the --images form (the --image and --left/--right forms take "
                    "--calib and always print JSON)");
    }
  }
  const markers::DetectorRequest request = Request(args);
  if (args.Has("image") && (args.Has("left") || args.Has("right"))) {
    ThrowBadInput("give either --image (one camera) or --left and --right, not both");
  }
  const StereoCalibrationFile calib = LoadStereoCalibration(args.Required("calib"));
  nlohmann::json out;
  out["markers"] = nlohmann::json::array();
  if (const auto image_path = args.Value("image")) {
    const Image8 image = LoadGreyImage(*image_path);
    const auto detector = Detector(request, image.width);
    for (const auto& m : markers::DetectMono(*detector, image, calib.rig.left()))
      out["markers"].push_back(MarkerPoseJson(m));
    out["rejected"] = RejectedJson(detector->Detect(image, calib.rig.left()).rejected);
  } else {
    FramePair frames;
    frames.left = LoadGreyImage(args.Required("left"));
    frames.right = LoadGreyImage(args.Required("right"));
    const auto detector = Detector(request, frames.left.width);
    const markers::StereoDetections d = markers::DetectStereo(*detector, frames, calib.rig);
    for (const auto& m : d.markers) out["markers"].push_back(MarkerPoseJson(m));
    out["rejected_left"] = RejectedJson(d.left.rejected);
    out["rejected_right"] = RejectedJson(d.right.rejected);
    out["rejected_stereo"] = RejectedJson(d.rejected);
  }
  context.out << out.dump(2) << "\n";
  return kExitOk;
}

int RunMarkers(const std::vector<std::string>& raw, CommandContext& context) {
  const ParsedArgs args(raw, OptionSpec{{"type", "ids", "size-mm", "out", "left", "right", "image",
                                         "calib", "images", "calibration"},
                                        {"json"}});
  if (args.positionals().size() != 1) {
    ThrowBadInput("markers needs one action (sheet or detect), got " +
                  std::to_string(args.positionals().size()));
  }
  const std::string& action = args.positionals()[0];
  if (action == "sheet") return RunSheet(args, context);
  if (action == "detect") return RunDetect(args, context);
  ThrowBadInput("markers: unknown action '" + action + "' (sheet or detect)");
}

[[maybe_unused]] const bool kRegistered = RegisterCommand(
    {"markers", "print marker sheets and detect 3D markers",
     "Usage:\n"
     "  waymark-cli markers sheet --type T --ids 5-8 [--size-mm 60] --out sheet.svg|sheet.pdf\n"
     "      Vector sheet at exact scale (print at 100 %) with a 100 mm scale-check ruler and\n"
     "      the id beside each marker; SVG: more pages go to sheet-2.svg, ...; PDF: one file,\n"
     "      one A4 page per sheet page (Helvetica text, no embedded fonts).\n"
     "  waymark-cli markers detect --type T --left L.png --right R.png --calib calib.json\n"
     "                             [--size-mm 60] [--ids 5-8]\n"
     "  waymark-cli markers detect --type T --image L.png --calib calib.json [--size-mm 60]\n"
     "                             [--ids 5-8]\n"
     "      Prints the poses camera_from_marker (mm, thesis Euler degrees) and the rejected\n"
     "      candidates with their reasons as JSON. --image: one camera (the calibration's\n"
     "      left), pose from the image points (PnP); any type.\n"
     "  waymark-cli markers detect --images DIR [--type T[,T...]] [--size-mm 60[,T=MM...]]\n"
     "                             [--ids 5-8] [--calibration RIG.json] [--json]\n"
     "      Detects in every image of DIR (png, jpg, bmp, tif, pgm; sorted by name) and prints\n"
     "      per image the markers found: type, id, quality (0..1) and the raw pixel position of\n"
     "      each layout point. Without --type every type is tried (artm-b standing for both\n"
     "      ARTM forms); --size-mm 50,qrcm=80 gives the types their own sizes. With\n"
     "      --calibration (a stereo calibration file) DIR is a capture directory (capture.json\n"
     "      listing left/right pairs, docs/capture.md, as `sim capture` writes it): both images\n"
     "      of each pair are searched and the markers seen in both get their pose\n"
     "      camera_from_marker (left camera, mm and thesis Euler degrees). --json\n"
     "      prints one JSON document instead of the text. Exit 0 when some marker was found,\n"
     "      1 when none was found in any image, 2 on bad input.\n"
     "  Types: " +
         MarkerTypeNames() + ".",
     RunMarkers});

}  // namespace
}  // namespace waymark::cli

// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/calibration/calibration_io.h"

#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
#include <sstream>

#include "engine/core/errors.h"

namespace waymark::calibration {
namespace {

using nlohmann::json;

void WriteAtomically(const std::filesystem::path& path, const std::string& text) {
  const std::filesystem::path temp = path.string() + ".tmp";
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    if (!out) {
      throw EnvironmentError(EnvironmentKind::kFileSystem, "cannot write " + temp.string() +
                                                               ": check that the folder exists "
                                                               "and is writable");
    }
    out << text;
    out.flush();
    if (!out) {
      throw EnvironmentError(EnvironmentKind::kFileSystem,
                             "writing " + temp.string() + " failed (disk full?)");
    }
  }
  std::error_code error;
  std::filesystem::rename(temp, path, error);
  if (error) {
    std::filesystem::remove(temp, error);
    throw EnvironmentError(EnvironmentKind::kFileSystem,
                           "cannot replace " + path.string() + ": " + error.message());
  }
}

json CameraToJson(const CameraModel& cam) {
  const Intrinsics& k = cam.intrinsics();
  const Distortion& d = cam.distortion();
  return {{"width", cam.width()}, {"height", cam.height()},
          {"fx", k.fx},           {"fy", k.fy},
          {"cx", k.cx},           {"cy", k.cy},
          {"skew", k.skew},       {"k1", d.k1},
          {"k2", d.k2},           {"k3", d.k3},
          {"p1", d.p1},           {"p2", d.p2}};
}

double Number(const json& object, const char* key, const std::string& where) {
  if (!object.is_object() || !object.contains(key) || !object.at(key).is_number()) {
    ThrowBadInput(where + "." + key + ": missing or not a number");
  }
  return object.at(key).get<double>();
}

CameraModel CameraFromJson(const json& j, const std::string& where) {
  return CameraModel(
      static_cast<int>(Number(j, "width", where)), static_cast<int>(Number(j, "height", where)),
      Intrinsics{Number(j, "fx", where), Number(j, "fy", where), Number(j, "cx", where),
                 Number(j, "cy", where), Number(j, "skew", where)},
      Distortion{Number(j, "k1", where), Number(j, "k2", where), Number(j, "k3", where),
                 Number(j, "p1", where), Number(j, "p2", where)});
}

std::string MatrixRows(const Eigen::MatrixXd& m) {
  std::ostringstream out;
  out.precision(17);
  out << "[";
  for (int r = 0; r < m.rows(); ++r) {
    for (int c = 0; c < m.cols(); ++c) {
      out << (r == 0 && c == 0 ? "" : ", ") << m(r, c);
    }
  }
  out << "]";
  return out.str();
}

json VerdictToJson(const CalibrationFileVerdict& verdict) {
  json reasons = json::array();
  for (const CalibrationFileReason& r : verdict.reasons) {
    reasons.push_back({{"level", r.level},
                       {"rule", r.rule},
                       {"source", r.source},
                       {"value", r.value},
                       {"limit", r.limit},
                       {"unit", r.unit},
                       {"message", r.message}});
  }
  return {{"level", verdict.level}, {"reasons", reasons}};
}

CalibrationFileVerdict VerdictFromJson(const json& j) {
  CalibrationFileVerdict verdict;
  if (!j.is_object()) return verdict;
  verdict.level = j.value("level", "");
  if (j.contains("reasons") && j["reasons"].is_array()) {
    for (const json& r : j["reasons"]) {
      if (!r.is_object()) continue;
      verdict.reasons.push_back({r.value("level", ""), r.value("rule", ""), r.value("source", ""),
                                 r.value("value", 0.0), r.value("limit", 0.0), r.value("unit", ""),
                                 r.value("message", "")});
    }
  }
  return verdict;
}

}  // namespace

void SaveMonoCalibration(const std::filesystem::path& path, const MonoCalibrationFile& f) {
  const Intrinsics& k = f.camera.intrinsics();
  const Distortion& d = f.camera.distortion();
  json views = json::array();
  for (const MonoCalibrationFile::View& v : f.views) {
    views.push_back({{"view", v.view},
                     {"used", v.used},
                     {"outlier", v.outlier},
                     {"reason", v.reason},
                     {"points", v.points},
                     {"rms_px", v.rms_px}});
  }
  const json root = {{"schema_version", 1},
                     {"kind", "mono"},
                     {"camera", f.camera_name},
                     {"width_px", f.camera.width()},
                     {"height_px", f.camera.height()},
                     {"fx", k.fx},
                     {"fy", k.fy},
                     {"cx", k.cx},
                     {"cy", k.cy},
                     {"skew", k.skew},
                     {"k1", d.k1},
                     {"k2", d.k2},
                     {"k3", d.k3},
                     {"p1", d.p1},
                     {"p2", d.p2},
                     {"parameter_std", f.parameter_std},
                     {"rms_px", f.rms_px},
                     {"mean_error_px", f.mean_error_px},
                     {"views", views},
                     {"verdict", VerdictToJson(f.verdict)}};
  WriteAtomically(path, root.dump(2) + "\n");
}

void SaveStereoCalibration(const std::filesystem::path& path, const StereoCalibrationFile& f) {
  const Eigen::Matrix4d m = f.rig.right_from_left().matrix();
  json rows = json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  const json root = {{"schema_version", kCalibrationFileSchemaVersion},
                     {"kind", "waymark.stereo_calibration"},
                     {"rig_serial", f.rig_serial},
                     {"created_utc", f.created_utc},
                     {"left", CameraToJson(f.rig.left())},
                     {"right", CameraToJson(f.rig.right())},
                     {"right_from_left", rows},
                     {"metrics",
                      {{"mean_error_left_px", f.mean_error_left_px},
                       {"mean_error_right_px", f.mean_error_right_px},
                       {"rectification_error_px", f.rectification_error_px},
                       {"view_count", f.view_count},
                       {"rms_left_px", f.rms_left_px},
                       {"rms_right_px", f.rms_right_px},
                       {"rms_px", f.rms_px}}},
                     {"verdict", VerdictToJson(f.verdict)}};
  WriteAtomically(path, root.dump(2) + "\n");
}

StereoCalibrationFile LoadStereoCalibration(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) {
    throw EnvironmentError(EnvironmentKind::kFileSystem, "cannot read " + path.string());
  }
  json root;
  try {
    in >> root;
  } catch (const json::parse_error& error) {
    ThrowBadInput(path.string() + ": not valid JSON (" + error.what() + ")");
  }
  const std::string where = path.string();
  const int version = static_cast<int>(Number(root, "schema_version", where));
  if (version > kCalibrationFileSchemaVersion) {
    ThrowBadInput(where + ": schema_version " + std::to_string(version) +
                  " is newer than this Waymark understands (" +
                  std::to_string(kCalibrationFileSchemaVersion) + "); update Waymark to read it");
  }
  if (!root.contains("kind") || root["kind"] != "waymark.stereo_calibration") {
    ThrowBadInput(where + ".kind: expected \"waymark.stereo_calibration\"");
  }
  const json& rows = root.contains("right_from_left") ? root["right_from_left"] : json();
  if (!rows.is_array() || rows.size() != 4) {
    ThrowBadInput(where + ".right_from_left: expected a 4x4 matrix");
  }
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r) {
    if (!rows[r].is_array() || rows[r].size() != 4) {
      ThrowBadInput(where + ".right_from_left[" + std::to_string(r) + "]: expected 4 numbers");
    }
    for (int c = 0; c < 4; ++c) m(r, c) = rows[r][c].get<double>();
  }
  Eigen::Isometry3d iso;
  iso.matrix() = m;
  StereoCalibrationFile f;
  f.rig = StereoRig(CameraFromJson(root["left"], where + ".left"),
                    CameraFromJson(root["right"], where + ".right"), Pose(iso));
  f.rig_serial = root.value("rig_serial", "");
  f.created_utc = root.value("created_utc", "");
  if (root.contains("metrics")) {
    const json& metrics = root["metrics"];
    f.mean_error_left_px = metrics.value("mean_error_left_px", 0.0);
    f.mean_error_right_px = metrics.value("mean_error_right_px", 0.0);
    f.rectification_error_px = metrics.value("rectification_error_px", 0.0);
    f.view_count = metrics.value("view_count", 0);
    f.rms_left_px = metrics.value("rms_left_px", 0.0);
    f.rms_right_px = metrics.value("rms_right_px", 0.0);
    f.rms_px = metrics.value("rms_px", 0.0);
  }
  if (root.contains("verdict")) f.verdict = VerdictFromJson(root["verdict"]);
  return f;
}

namespace {

void WriteCamera(cv::FileStorage& fs, const CameraModel& cam, const std::string& suffix) {
  cv::Mat k;
  cv::eigen2cv(cam.K(), k);
  const Distortion& d = cam.distortion();
  const cv::Mat dist = (cv::Mat_<double>(1, 5) << d.k1, d.k2, d.p1, d.p2, d.k3);
  fs << "image_width" + suffix << cam.width();
  fs << "image_height" + suffix << cam.height();
  fs << "camera_matrix" + suffix << k;
  fs << "distortion_coefficients" + suffix << dist;
}

cv::FileStorage OpenForWrite(const std::filesystem::path& path) {
  cv::FileStorage fs;
  try {
    fs.open(path.string(), cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
  } catch (const cv::Exception&) {
  }
  if (!fs.isOpened()) {
    throw EnvironmentError(EnvironmentKind::kFileSystem, "cannot write " + path.string());
  }
  return fs;
}

}  // namespace

void ExportOpenCvYaml(const std::filesystem::path& path, const CameraModel& camera) {
  cv::FileStorage fs = OpenForWrite(path);
  WriteCamera(fs, camera, "");
}

void ExportOpenCvStereoYaml(const std::filesystem::path& path, const StereoRig& rig) {
  cv::FileStorage fs = OpenForWrite(path);
  WriteCamera(fs, rig.left(), "_left");
  WriteCamera(fs, rig.right(), "_right");
  const Eigen::Matrix3d rotation = rig.right_from_left().rotation();
  const Eigen::Vector3d translation = rig.right_from_left().translation();
  // E = [t]x R maps a left ray to the right epipolar line; F = K_r^-T E K_l^-1 does the same
  // for (undistorted) pixels, as cv::stereoCalibrate returns them.
  Eigen::Matrix3d tx;
  tx << 0, -translation.z(), translation.y(), translation.z(), 0, -translation.x(),
      -translation.y(), translation.x(), 0;
  const Eigen::Matrix3d essential = tx * rotation;
  const Eigen::Matrix3d fundamental =
      rig.right().K().inverse().transpose() * essential * rig.left().K().inverse();
  const Rectification& rect = rig.ComputeRectification();
  // Q as cv::stereoRectify: [x y d 1] -> [X Y Z W] with Tx = P2(0,3) / P2(0,0) (= -baseline).
  const Eigen::Matrix<double, 3, 4>& pl = rect.projection_left;
  const Eigen::Matrix<double, 3, 4>& pr = rect.projection_right;
  const double tx_m = pr(0, 3) / pr(0, 0);
  Eigen::Matrix4d q = Eigen::Matrix4d::Zero();
  q(0, 0) = 1.0;
  q(0, 3) = -pl(0, 2);
  q(1, 1) = 1.0;
  q(1, 3) = -pl(1, 2);
  q(2, 3) = pl(0, 0);
  q(3, 2) = -1.0 / tx_m;
  q(3, 3) = (pl(0, 2) - pr(0, 2)) / tx_m;
  cv::Mat r, t, e, f, r1, r2, p1, p2, qm;
  cv::eigen2cv(rotation, r);
  cv::eigen2cv(translation, t);
  cv::eigen2cv(essential, e);
  cv::eigen2cv(fundamental, f);
  cv::eigen2cv(rect.rect_from_left, r1);
  cv::eigen2cv(rect.rect_from_right, r2);
  cv::eigen2cv(Eigen::Matrix<double, 3, 4>(pl), p1);
  cv::eigen2cv(Eigen::Matrix<double, 3, 4>(pr), p2);
  cv::eigen2cv(q, qm);
  fs << "R" << r << "T" << t << "E" << e << "F" << f << "R1" << r1 << "R2" << r2 << "P1" << p1
     << "P2" << p2 << "Q" << qm;
}

std::string RosCameraInfoYaml(const StereoRig& rig, bool left, const std::string& camera_name) {
  const CameraModel& cam = left ? rig.left() : rig.right();
  const Rectification& rect = rig.ComputeRectification();
  const Distortion& d = cam.distortion();
  Eigen::Matrix<double, 1, 5> dist;
  dist << d.k1, d.k2, d.p1, d.p2, d.k3;
  std::ostringstream out;
  out << "image_width: " << cam.width() << "\n"
      << "image_height: " << cam.height() << "\n"
      << "camera_name: " << camera_name << "\n"
      << "camera_matrix:\n  rows: 3\n  cols: 3\n  data: " << MatrixRows(cam.K()) << "\n"
      << "distortion_model: plumb_bob\n"
      << "distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: " << MatrixRows(dist) << "\n"
      << "rectification_matrix:\n  rows: 3\n  cols: 3\n  data: "
      << MatrixRows(left ? rect.rect_from_left : rect.rect_from_right) << "\n"
      << "projection_matrix:\n  rows: 3\n  cols: 4\n  data: "
      << MatrixRows(left ? rect.projection_left : rect.projection_right) << "\n";
  return out.str();
}

void ExportRosCameraInfo(const std::filesystem::path& path, const StereoRig& rig, bool left,
                         const std::string& camera_name) {
  WriteAtomically(path, RosCameraInfoYaml(rig, left, camera_name));
}

}  // namespace waymark::calibration

// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/workflows/hand_eye_store.h"

#include <cmath>
#include <fstream>
#include <iterator>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "engine/calibration/kinematic_identification.h"
#include "engine/core/errors.h"
#include "engine/core/validation.h"

namespace waymark::workflows {
namespace {

std::vector<std::uint8_t> ReadBytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw EnvironmentError(EnvironmentKind::kFileSystem, "cannot read " + file.string());
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::vector<std::uint8_t> EncodePng(const Image8& image) {
  const cv::Mat mat(image.height, image.width, CV_8UC1,
                    const_cast<std::uint8_t*>(image.pixels.data()));
  std::vector<std::uint8_t> bytes;
  if (!cv::imencode(".png", mat, bytes)) {
    throw EnvironmentError(EnvironmentKind::kFileSystem, "cannot encode a view image as PNG");
  }
  return bytes;
}

}  // namespace

std::vector<std::string> HandEyeSaveOptions::Validate() const {
  std::vector<std::string> problems;
  if (robot_serial.empty())
    problems.push_back("robot_serial: empty (the robot controller's serial)");
  if (robot_model.empty()) problems.push_back("robot_model: empty");
  if (rig_serial.empty()) problems.push_back("rig_serial: empty (the stereo rig's serial)");
  return problems;
}

store::HandEyeCalibrationRecord ToHandEyeRecord(const HandEyeSessionResult& result,
                                                store::RobotId robot, store::CameraRigId rig,
                                                const std::vector<store::ImageHash>& view_images) {
  const calibration::HandEyeResult& c = result.calibration;
  store::HandEyeCalibrationRecord record;
  record.robot = robot;
  record.rig = rig;
  record.flange_from_camera = c.flange_from_camera.WithFrames(Frame::Flange(), Frame::Camera());
  record.method = (c.initial_method.empty() ? std::string("closed-form") : c.initial_method) + "+" +
                  calibration::ToString(c.refinement_used);
  if (result.kinematics_identified) {
    record.method += "+kinematics";
    record.kinematics_json = calibration::DhParametersToJson(result.kinematics);
  }
  double sum_t2 = 0.0, sum_r2 = 0.0;
  for (const calibration::ChainError& e : c.chain_errors) {
    sum_t2 += e.translation_mm * e.translation_mm;
    sum_r2 += e.rotation_deg * e.rotation_deg;
  }
  if (!c.chain_errors.empty()) {
    record.translation_rms_mm = std::sqrt(sum_t2 / c.chain_errors.size());
    record.rotation_rms_deg = std::sqrt(sum_r2 / c.chain_errors.size());
  }
  for (std::size_t i = 0; i < result.views.size(); ++i) {
    const HandEyeSessionView& v = result.views[i];
    store::HandEyeViewRecord view;
    view.view_index = v.index;
    view.base_from_flange = v.base_from_flange.WithFrames(Frame::Base(), Frame::Flange());
    view.camera_from_plate = v.camera_from_plate
                                 ? v.camera_from_plate->WithFrames(Frame::Camera(), Frame::Plate())
                                 : Pose::Identity().WithFrames(Frame::Camera(), Frame::Plate());
    if (i < view_images.size()) view.image = view_images[i];
    view.accepted = v.accepted;
    view.rejection_reason = v.accepted ? "" : (v.rejection.empty() ? "not used" : v.rejection);
    record.views.push_back(std::move(view));
  }
  return record;
}

robot::DhParameters KinematicsOf(const store::HandEyeCalibrationRecord& record) {
  if (record.kinematics_json.empty()) return robot::DhParameters::NominalUr10();
  try {
    return calibration::ParseDhParametersJson(record.kinematics_json);
  } catch (const BadInput& e) {
    ThrowBadInput("hand-eye calibration " + std::to_string(record.id.value()) +
                  ": stored kinematics unreadable (" + e.what() +
                  "); calibrate the hand-eye again");
  }
}

SavedHandEye SaveHandEyeCalibration(store::Store& store, const HandEyeSessionResult& result,
                                    const HandEyeSaveOptions& options) {
  ThrowIfProblems("hand-eye save options", options.Validate());
  if (!result.IsUsable()) {
    ThrowBadInput("the hand-eye calibration is not usable (" + ToString(result.status) +
                  "): nothing to save");
  }
  // Images first (each PutImage is atomic on its own; unreferenced ones are garbage-collected).
  std::vector<store::ImageHash> images(result.views.size());
  if (options.save_images) {
    for (std::size_t i = 0; i < result.views.size(); ++i) {
      const HandEyeSessionView& v = result.views[i];
      if (!v.left_file.empty()) {
        images[i] = store.PutImage(ReadBytes(v.left_file));
      } else if (!v.left_image.pixels.empty()) {
        images[i] = store.PutImage(EncodePng(v.left_image));
      }
    }
  }
  SavedHandEye saved;
  store.Atomically([&] {
    if (const auto robot = store.RobotBySerial(options.robot_serial)) {
      saved.robot = robot->id;
    } else {
      store::RobotRecord r;
      r.serial = options.robot_serial;
      r.model = options.robot_model;
      saved.robot = store.AddRobot(r);
      saved.robot_created = true;
    }
    if (const auto rig = store.CameraRigBySerial(options.rig_serial)) {
      saved.rig = rig->id;
    } else {
      store::CameraRigRecord r;
      r.serial = options.rig_serial;
      saved.rig = store.AddCameraRig(r);
      saved.rig_created = true;
    }
    saved.id = store.SaveHandEyeCalibration(ToHandEyeRecord(result, saved.robot, saved.rig, images),
                                            options.activate);
  });
  return saved;
}

}  // namespace waymark::workflows

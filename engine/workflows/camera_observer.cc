// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/workflows/camera_observer.h"

#include <chrono>

#include "engine/core/errors.h"
#include "engine/core/validation.h"

namespace waymark::workflows {

CameraMarkerObserver::CameraMarkerObserver(CameraPair& cameras,
                                           std::shared_ptr<const markers::MarkerDetector> detector,
                                           StereoRig rig, mapping::MarkerMap map,
                                           mapping::LocateOptions locate,
                                           markers::StereoPoseOptions pose)
    : cameras_(cameras),
      detector_(std::move(detector)),
      rig_(std::move(rig)),
      map_(std::move(map)),
      locate_(std::move(locate)),
      pose_(std::move(pose)) {
  Require(detector_ != nullptr, "CameraMarkerObserver needs a marker detector");
  std::vector<std::string> problems = locate_.Validate();
  for (const std::string& p : pose_.Validate()) problems.push_back(p);
  ThrowIfProblems("marker observer options", problems);
  if (cameras_.Width() != rig_.left().width() || cameras_.Height() != rig_.left().height()) {
    ThrowBadInput("the cameras deliver " + std::to_string(cameras_.Width()) + " x " +
                  std::to_string(cameras_.Height()) + " images but the stereo calibration is for " +
                  std::to_string(rig_.left().width()) + " x " +
                  std::to_string(rig_.left().height()) +
                  "; use the calibration of these cameras at this resolution");
  }
}

servoing::ObjectSighting CameraMarkerObserver::Observe() {
  const auto start = std::chrono::steady_clock::now();
  const FramePair frames = cameras_.Grab();
  const markers::StereoDetections seen = markers::DetectStereo(*detector_, frames, rig_, pose_);
  const mapping::LocateResult located = mapping::LocateObject(map_, rig_, seen.markers, locate_);
  servoing::ObjectSighting s;
  s.located = located.located();
  s.why = located.message;
  if (located.camera_from_object) s.camera_from_object = *located.camera_from_object;
  s.covariance = located.covariance;
  for (const mapping::MarkerUse& use : located.markers) {
    if (use.used) ++s.markers_used;
  }
  s.dropped = located.dropped;
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return s;
}

}  // namespace waymark::workflows

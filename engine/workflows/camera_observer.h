// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A servoing::ObjectObserver on the live cameras (DESIGN.md "Data flow of one pick"): grab a
// stereo pair, detect the markers in both raw images (markers::DetectStereo: only the feature
// points are undistorted), and locate the object through the map (mapping::LocateObject: markers
// that disagree with the map are dropped, too few left is "not located"). A lost camera
// (EnvironmentError kCamera from Grab) propagates, as the servo loop expects.

#include <memory>

#include "engine/camera/camera_pair.h"
#include "engine/camera/stereo_rig.h"
#include "engine/mapping/map.h"
#include "engine/mapping/map_use.h"
#include "engine/markers/marker.h"
#include "engine/markers/stereo_pose.h"
#include "engine/servoing/servo.h"

namespace waymark::workflows {

class CameraMarkerObserver final : public servoing::ObjectObserver {
 public:
  // `cameras` must outlive this object. Throws BadInput for invalid options and when the
  // cameras' image size is not the stereo calibration's.
  CameraMarkerObserver(CameraPair& cameras, std::shared_ptr<const markers::MarkerDetector> detector,
                       StereoRig rig, mapping::MarkerMap map, mapping::LocateOptions locate = {},
                       markers::StereoPoseOptions pose = {});

  servoing::ObjectSighting Observe() override;

 private:
  CameraPair& cameras_;
  std::shared_ptr<const markers::MarkerDetector> detector_;
  StereoRig rig_;
  mapping::MarkerMap map_;
  mapping::LocateOptions locate_;
  markers::StereoPoseOptions pose_;
};

}  // namespace waymark::workflows

// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The servo loop's eyes on live cameras (DESIGN.md "Data flow of one pick"): grab a stereo pair,
// detect the markers in both raw images (markers::DetectStereo: only the feature points are
// undistorted), and locate the object through the marker map (mapping::LocateObject, Eq. 53,
// with its consistency check). camera_from_object maps OCS to the left camera frame; the
// covariance is the map's (right perturbation, OCS). A lost camera throws EnvironmentError from
// CameraPair::Grab, which the servo loop turns into kCameraLost with the robot stopped.

#include "engine/camera/camera_pair.h"
#include "engine/camera/stereo_rig.h"
#include "engine/mapping/map.h"
#include "engine/mapping/map_use.h"
#include "engine/markers/marker.h"
#include "engine/markers/stereo_pose.h"
#include "engine/servoing/servo.h"

namespace waymark::servoing {

class MapObserver final : public ObjectObserver {
 public:
  // Every reference must outlive the observer. Throws BadInput on invalid options.
  MapObserver(CameraPair& cameras, const markers::MarkerDetector& detector, const StereoRig& rig,
              const mapping::MarkerMap& map, mapping::LocateOptions locate = {},
              markers::StereoPoseOptions stereo = {});

  ObjectSighting Observe() override;

  // The detections and the map's verdict of the last Observe() (for the job log and the GUI).
  const markers::StereoDetections& last_detections() const { return last_detections_; }
  const mapping::LocateResult& last_locate() const { return last_locate_; }

 private:
  CameraPair& cameras_;
  const markers::MarkerDetector& detector_;
  const StereoRig& rig_;
  const mapping::MarkerMap& map_;
  mapping::LocateOptions locate_;
  markers::StereoPoseOptions stereo_;
  markers::StereoDetections last_detections_;
  mapping::LocateResult last_locate_;
};

// The sighting a LocateResult gives (shared by every observer that ends in LocateObject).
ObjectSighting SightingFrom(const mapping::LocateResult& located, double seconds);

}  // namespace waymark::servoing

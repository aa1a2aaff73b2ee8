// SPDX-License-Identifier: GPL-3.0-or-later
// Live sightings: CameraPair::Grab -> markers::DetectStereo -> mapping::LocateObject.
#include "engine/servoing/map_observer.h"

#include <chrono>

#include "engine/core/validation.h"

namespace waymark::servoing {

ObjectSighting SightingFrom(const mapping::LocateResult& located, double seconds) {
  ObjectSighting s;
  s.located = located.located();
  s.seconds = seconds;
  s.dropped = located.dropped;
  for (const mapping::MarkerUse& m : located.markers) s.markers_used += m.used ? 1 : 0;
  if (s.located) {
    s.camera_from_object = *located.camera_from_object;
    s.covariance = located.covariance;
  } else {
    s.why = located.message;
  }
  return s;
}

MapObserver::MapObserver(CameraPair& cameras, const markers::MarkerDetector& detector,
                         const StereoRig& rig, const mapping::MarkerMap& map,
                         mapping::LocateOptions locate, markers::StereoPoseOptions stereo)
    : cameras_(cameras),
      detector_(detector),
      rig_(rig),
      map_(map),
      locate_(locate),
      stereo_(stereo) {
  ThrowIfProblems("locate options", locate_.Validate());
  ThrowIfProblems("stereo pose options", stereo_.Validate());
}

ObjectSighting MapObserver::Observe() {
  const auto started = std::chrono::steady_clock::now();
  const FramePair frames = cameras_.Grab();  // throws EnvironmentError when the pair is lost
  last_detections_ = markers::DetectStereo(detector_, frames, rig_, stereo_);
  last_locate_ = mapping::LocateObject(map_, rig_, last_detections_.markers, locate_);
  return SightingFrom(
      last_locate_,
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
}

}  // namespace waymark::servoing

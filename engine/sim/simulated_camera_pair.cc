// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/sim/simulated_camera_pair.h"

#include <cmath>

#include "engine/core/errors.h"
#include "engine/core/random.h"

namespace waymark::sim {

SimulatedCameraPair::SimulatedCameraPair(Scenario scenario, PoseProvider world_from_left,
                                         Clock clock)
    : scenario_(std::move(scenario)),
      provider_(std::move(world_from_left)),
      clock_(std::move(clock)) {
  scene_ = std::make_unique<Scene>(BuildScene(scenario_));
  renderer_ = std::make_unique<Renderer>(*scene_, scenario_.render);
  exposure_us_ = scenario_.exposure.exposure_us;
  gain_db_ = scenario_.exposure.gain_db;
}

void SimulatedCameraPair::Open() {
  state_ = CameraPairState::kOpen;
  last_error_.clear();
}

void SimulatedCameraPair::Close() { state_ = CameraPairState::kClosed; }

CameraPairStatus SimulatedCameraPair::Status() const {
  return {state_,
          "simulated: Jai GO-5000-PGE x2 (" + std::to_string(Width()) + " x " +
              std::to_string(Height()) + ")",
          last_error_};
}

void SimulatedCameraPair::SetExposureUs(double exposure_us) {
  Require(std::isfinite(exposure_us) && exposure_us >= 1.0 && exposure_us <= 1e7,
          "exposure_us must be in [1, 1e7], got " + std::to_string(exposure_us));
  exposure_us_ = exposure_us;
}

void SimulatedCameraPair::SetGainDb(double gain_db) {
  Require(std::isfinite(gain_db) && gain_db >= 0.0 && gain_db <= 48.0,
          "gain_db must be in [0, 48], got " + std::to_string(gain_db));
  gain_db_ = gain_db;
}

Pose SimulatedCameraPair::TrueWorldFromLeft() const {
  return provider_ ? provider_() : scenario_.world_from_camera_view;
}

GroundTruth SimulatedCameraPair::Truth() const {
  return ComputeGroundTruth(scenario_, *scene_, TrueWorldFromLeft());
}

FramePair SimulatedCameraPair::Grab() {
  if (state_ != CameraPairState::kOpen) {
    throw EnvironmentError(EnvironmentKind::kCamera,
                           "the simulated camera pair is not open; call Open() first");
  }
  if (!injected_failure_.empty()) {
    last_error_ = injected_failure_;
    injected_failure_.clear();
    state_ = CameraPairState::kError;
    throw EnvironmentError(EnvironmentKind::kCamera, last_error_);
  }
  const std::uint64_t id = next_pair_id_++;
  const Pose world_from_left = TrueWorldFromLeft();
  const Pose world_from_right = world_from_left * scenario_.rig.left_from_right;
  const auto timestamp = clock_ ? clock_() : std::chrono::nanoseconds(100'000'000LL * id);
  FramePair pair;
  pair.pair_id = id;
  const auto render = [&](const CameraOptions& optics, const Pose& pose, const char* side) {
    const CameraModel camera = optics.Model();
    const RadianceImage radiance = renderer_->RenderOptics(camera, optics, pose);
    const std::uint64_t seed =
        MixSeed(MixSeed(scenario_.seed, HashName(std::string("noise:") + side)), id);
    return ExposeImage(radiance, scenario_.noise, exposure_us_, gain_db_,
                       scenario_.exposure.electrons_per_us, seed);
  };
  pair.left = render(scenario_.rig.left, world_from_left, "left");
  pair.right = render(scenario_.rig.right, world_from_right, "right");
  for (FrameMetadata* m : {&pair.left_meta, &pair.right_meta}) {
    m->sequence = id;
    m->timestamp = timestamp;
    m->exposure_us = exposure_us_;
    m->gain_db = gain_db_;
  }
  return pair;
}

}  // namespace waymark::sim

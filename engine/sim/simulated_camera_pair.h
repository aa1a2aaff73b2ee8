// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// SimulatedCameraPair: the CameraPair device interface on the simulator. Each Grab() renders
// the scene from the current TRUE pose of the left camera (asked from a provider, so that a
// simulated robot can move the rig, vibration included), through the true camera models,
// with exposure/gain and sensor noise. Images are deterministic for a given scenario seed and
// pair id. The ground truth is available from this class for tests and experiments; code under
// test only sees the CameraPair interface.

#include <chrono>
#include <functional>
#include <memory>

#include "engine/camera/camera_pair.h"
#include "engine/sim/ground_truth.h"
#include "engine/sim/renderer.h"
#include "engine/sim/scenario.h"
#include "engine/sim/scene.h"

namespace waymark::sim {

class SimulatedCameraPair : public CameraPair {
 public:
  // True pose of the left camera in the world at the moment of a grab.
  using PoseProvider = std::function<Pose()>;
  // Simulated time of a grab (for timestamps); default: 100 ms per pair.
  using Clock = std::function<std::chrono::nanoseconds()>;

  // Without a provider the camera stays at scenario.world_from_camera_view.
  explicit SimulatedCameraPair(Scenario scenario, PoseProvider world_from_left = {},
                               Clock clock = {});

  void Open() override;
  void Close() override;
  CameraPairStatus Status() const override;
  FramePair Grab() override;
  void SetExposureUs(double exposure_us) override;
  double ExposureUs() const override { return exposure_us_; }
  void SetGainDb(double gain_db) override;
  double GainDb() const override { return gain_db_; }
  int Width() const override { return scenario_.rig.left.width_px; }
  int Height() const override { return scenario_.rig.left.height_px; }

  void SetPoseProvider(PoseProvider provider) { provider_ = std::move(provider); }
  // Makes the next Grab() fail with EnvironmentError, as a lost camera would (tests of callers).
  void InjectFailure(const std::string& message) { injected_failure_ = message; }

  // For tests and experiments only.
  const Scenario& scenario() const { return scenario_; }
  const Scene& scene() const { return *scene_; }
  GroundTruth Truth() const;  // at the current provider pose
  Pose TrueWorldFromLeft() const;

 private:
  Scenario scenario_;
  std::unique_ptr<Scene> scene_;
  std::unique_ptr<Renderer> renderer_;
  PoseProvider provider_;
  Clock clock_;
  CameraPairState state_ = CameraPairState::kClosed;
  std::string last_error_;
  std::string injected_failure_;
  double exposure_us_ = 0.0;
  double gain_db_ = 0.0;
  std::uint64_t next_pair_id_ = 1;
};

}  // namespace waymark::sim

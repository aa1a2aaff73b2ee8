// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Experiment `marker-clutter` (issue 5 target "no false detection"): simulated scenes of clutter
// without any marker - random polygons, straight edges, discs, rings, propeller-like sectors,
// square frames with random content, bit-grid patches without a border and rows of text-like
// blobs, on a plane at a random tilt and distance in front of the left camera - and every
// available detector must report zero markers. Candidates the detectors looked at and rejected
// are counted too (evidence that the clutter did reach their id checks).

#include <cstdint>
#include <string>
#include <vector>

#include "engine/markers/marker.h"
#include "engine/pattern/planar_pattern.h"
#include "engine/sim/scenario.h"
#include "tests/experiments/handeye_experiment.h"
#include "tests/experiments/marker_kits.h"

namespace waymark::experiments {

struct ClutterOptions {
  int scenes = 1000;   // images per detector
  int width_px = 640;  // rendering size (field of view of the full sensor kept)
  int height_px = 512;
  int shapes_per_scene = 60;  // clutter primitives per scene
  std::uint64_t seed = 1;

  std::vector<std::string> Validate() const;  // "field: rule, got value"
};

// One clutter pattern (side_m x side_m, centred on the origin), deterministic for a seed.
pattern::PlanarPattern MakeClutterPattern(std::uint64_t seed, int shapes, double side_m);

struct ClutterDetectorResult {
  markers::MarkerType type = markers::MarkerType::kFpm;
  int images = 0;
  int images_with_detections = 0;
  int false_markers = 0;  // every reported marker is false: no marker is in the scene
  long long rejected_candidates = 0;
  double detect_seconds = 0.0;        // total detection time
  std::vector<std::string> examples;  // first few false detections: "scene 17: id 5"
};

struct ClutterResult {
  int scenes = 0;
  int width_px = 0;
  int height_px = 0;
  std::vector<ClutterDetectorResult> detectors;
  double seconds = 0.0;
};

ClutterResult RunClutterExperiment(const sim::Scenario& scenario,
                                   const std::vector<const MarkerKit*>& kits,
                                   const ClutterOptions& options);

ExperimentReport FormatClutter(const ClutterResult& result, const ClutterOptions& options);

}  // namespace waymark::experiments

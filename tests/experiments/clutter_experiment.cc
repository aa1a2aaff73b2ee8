// SPDX-License-Identifier: GPL-3.0-or-later
#include "tests/experiments/clutter_experiment.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/random.h"
#include "engine/core/units.h"
#include "engine/core/validation.h"
#include "engine/sim/renderer.h"
#include "engine/sim/scene.h"

namespace waymark::experiments {
namespace {

constexpr double kTwoPi = 2.0 * kPi;

double Dark(Random& rng) { return rng.Uniform(0.02, 0.2); }
double Light(Random& rng) { return rng.Uniform(0.6, 0.9); }

Eigen::Vector2d Rotate(const Eigen::Vector2d& v, double a) {
  return {std::cos(a) * v.x() - std::sin(a) * v.y(), std::sin(a) * v.x() + std::cos(a) * v.y()};
}

std::vector<Eigen::Vector2d> RotatedRect(const Eigen::Vector2d& c, double w, double h, double a) {
  return {c + Rotate({-w / 2, -h / 2}, a), c + Rotate({w / 2, -h / 2}, a),
          c + Rotate({w / 2, h / 2}, a), c + Rotate({-w / 2, h / 2}, a)};
}

void AddPrimitive(pattern::PlanarPattern& p, Random& rng, double side_m) {
  const double half = side_m / 2.0;
  const Eigen::Vector2d c(rng.Uniform(-half, half), rng.Uniform(-half, half));
  const double size = side_m * rng.Uniform(0.02, 0.15);
  const double angle = rng.Uniform(0.0, kTwoPi);
  switch (static_cast<int>(rng.Uniform(0.0, 9.0))) {
    case 0: {  // random polygon (3..7 vertices, star-shaped around c)
      const int n = 3 + static_cast<int>(rng.Uniform(0.0, 5.0));
      std::vector<Eigen::Vector2d> v;
      for (int i = 0; i < n; ++i) {
        const double a = angle + kTwoPi * i / n + rng.Uniform(-0.3, 0.3);
        v.push_back(c + rng.Uniform(0.3, 1.0) * size * Eigen::Vector2d(std::cos(a), std::sin(a)));
      }
      p.Add(pattern::Polygon(v, rng.Uniform() < 0.7 ? Dark(rng) : Light(rng)));
      break;
    }
    case 1:  // long straight edge / bar
      p.Add(pattern::Polygon(
          RotatedRect(c, size * rng.Uniform(3.0, 8.0), size * rng.Uniform(0.05, 0.4), angle),
          Dark(rng)));
      break;
    case 2:  // disc
      p.Add(pattern::Circle(c, size / 2.0, rng.Uniform() < 0.8 ? Dark(rng) : Light(rng)));
      break;
    case 3:  // ring, sometimes with a dot (target-like)
      p.Add(pattern::Ring(c, size * rng.Uniform(0.2, 0.4), size / 2.0, Dark(rng)));
      if (rng.Uniform() < 0.5) p.Add(pattern::Circle(c, size * 0.1, Dark(rng)));
      break;
    case 4: {  // propeller-like: alternating sectors on a disc
      const int n = 2 * (1 + static_cast<int>(rng.Uniform(0.0, 3.0)));
      p.Add(pattern::Circle(c, size / 2.0, Light(rng)));
      for (int i = 0; i < n; i += 2) {
        p.Add(pattern::Sector(c, 0.0, size / 2.0, angle + kTwoPi * i / n,
                              angle + kTwoPi * (i + 1) / n, Dark(rng)));
      }
      break;
    }
    case 5: {  // square frame with random non-grid content (discs, triangles)
      p.Add(pattern::Polygon(RotatedRect(c, size, size, angle), Dark(rng)));
      const double inner = size * rng.Uniform(0.5, 0.8);
      p.Add(pattern::Polygon(RotatedRect(c, inner, inner, angle), Light(rng)));
      const int blobs = static_cast<int>(rng.Uniform(0.0, 5.0));
      for (int i = 0; i < blobs; ++i) {
        const Eigen::Vector2d o =
            c + Rotate({rng.Uniform(-0.3, 0.3) * inner, rng.Uniform(-0.3, 0.3) * inner}, angle);
        if (rng.Uniform() < 0.5) {
          p.Add(pattern::Circle(o, inner * rng.Uniform(0.05, 0.2), Dark(rng)));
        } else {
          const double r = inner * rng.Uniform(0.1, 0.25);
          p.Add(pattern::Polygon(
              {o + Rotate({-r, -r}, angle), o + Rotate({r, -r}, angle), o + Rotate({0, r}, angle)},
              Dark(rng)));
        }
      }
      break;
    }
    case 6: {  // bit-grid patch without a closed border (QR/ArUco-like texture)
      const int n = 4 + static_cast<int>(rng.Uniform(0.0, 6.0));
      const double cell = size / n;
      for (int y = 0; y < n; ++y) {
        for (int x = 0; x < n; ++x) {
          if (rng.Uniform() < 0.5) continue;
          const Eigen::Vector2d o =
              c + Rotate({(x - n / 2.0 + 0.5) * cell, (y - n / 2.0 + 0.5) * cell}, angle);
          p.Add(pattern::Polygon(RotatedRect(o, cell, cell, angle), Dark(rng)));
        }
      }
      break;
    }
    case 7: {  // a row of text-like blobs (letters of bars and dots)
      const int letters = 3 + static_cast<int>(rng.Uniform(0.0, 8.0));
      const double h = size * 0.3;
      for (int i = 0; i < letters; ++i) {
        const Eigen::Vector2d o = c + Rotate({i * h * 0.8, 0.0}, angle);
        const int strokes = 1 + static_cast<int>(rng.Uniform(0.0, 3.0));
        for (int s = 0; s < strokes; ++s) {
          const double w = h * rng.Uniform(0.1, 0.2);
          const double len = h * rng.Uniform(0.3, 1.0);
          const double a = angle + (rng.Uniform() < 0.5 ? 0.0 : kPi / 2) + rng.Uniform(-0.3, 0.3);
          p.Add(pattern::Polygon(
              RotatedRect(o + Rotate({rng.Uniform(-0.2, 0.2) * h, 0}, angle), w, len, a),
              Dark(rng)));
        }
        if (rng.Uniform() < 0.3) p.Add(pattern::Circle(o, h * 0.12, Dark(rng)));
      }
      break;
    }
    default: {  // checker patch (saddle points) 2x2 .. 4x4
      const int n = 2 + static_cast<int>(rng.Uniform(0.0, 3.0));
      const double cell = size / n;
      for (int y = 0; y < n; ++y) {
        for (int x = 0; x < n; ++x) {
          if ((x + y) % 2 != 0) continue;
          const Eigen::Vector2d o =
              c + Rotate({(x - n / 2.0 + 0.5) * cell, (y - n / 2.0 + 0.5) * cell}, angle);
          p.Add(pattern::Polygon(RotatedRect(o, cell, cell, angle), Dark(rng)));
        }
      }
      break;
    }
  }
}

}  // namespace

std::vector<std::string> ClutterOptions::Validate() const {
  std::vector<std::string> problems;
  if (scenes < 1 || scenes > 100000) {
    problems.push_back("scenes: must be in [1, 100000], got " + std::to_string(scenes));
  }
  if (width_px < 64 || height_px < 64 || width_px > 8192 || height_px > 8192) {
    problems.push_back("width_px/height_px: must be within 64 .. 8192, got " +
                       std::to_string(width_px) + "x" + std::to_string(height_px));
  }
  if (shapes_per_scene < 1 || shapes_per_scene > 2000) {
    problems.push_back("shapes_per_scene: must be in [1, 2000], got " +
                       std::to_string(shapes_per_scene));
  }
  return problems;
}

pattern::PlanarPattern MakeClutterPattern(std::uint64_t seed, int shapes, double side_m) {
  Require(shapes >= 1 && side_m > 0.0, "clutter: shapes >= 1 and side_m > 0 required");
  Random rng(seed);
  const double half = side_m / 2.0;
  pattern::PlanarPattern p("clutter", {-half, -half}, {half, half}, rng.Uniform(0.4, 0.85));
  for (int i = 0; i < shapes; ++i) AddPrimitive(p, rng, side_m);
  p.Prepare();
  return p;
}

ClutterResult RunClutterExperiment(const sim::Scenario& base,
                                   const std::vector<const MarkerKit*>& kits,
                                   const ClutterOptions& options) {
  const auto problems = options.Validate();
  ThrowIfProblems("marker-clutter options", problems);
  const auto start = std::chrono::steady_clock::now();
  sim::Scenario scenario = base;
  if (scenario.rig.left.width_px != options.width_px ||
      scenario.rig.left.height_px != options.height_px) {
    sim::SetResolution(scenario, options.width_px, options.height_px);
  }
  scenario.workstation.patterns.clear();
  scenario.workstation.parts.clear();
  const CameraModel camera = scenario.rig.left.Model();
  ClutterResult result;
  result.scenes = options.scenes;
  result.width_px = options.width_px;
  result.height_px = options.height_px;
  result.detectors.resize(kits.size());
  for (std::size_t k = 0; k < kits.size(); ++k) result.detectors[k].type = kits[k]->type;
  const Eigen::Matrix3d down = Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  for (int s = 0; s < options.scenes; ++s) {
    const std::uint64_t seed = MixSeed(options.seed, static_cast<std::uint64_t>(s));
    Random rng(MixSeed(seed, HashName("placement")));
    sim::Scene scene = sim::BuildScene(scenario);
    // The plane lies on the table, tilted about a random axis by up to 25 degrees; the camera
    // looks down at it from 350..600 mm.
    const double height = rng.Uniform(0.35, 0.6);
    const double tilt = RadFromDeg(rng.Uniform(0.0, 25.0));
    const double axis = rng.Uniform(0.0, kTwoPi);
    const Eigen::Matrix3d r =
        Eigen::AngleAxisd(tilt, Eigen::Vector3d(std::cos(axis), std::sin(axis), 0.0))
            .toRotationMatrix() *
        Eigen::AngleAxisd(rng.Uniform(0.0, kTwoPi), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    scene.planes.push_back({"clutter", Pose(r, Eigen::Vector3d(0.0, 0.0, 0.01)),
                            MakeClutterPattern(MixSeed(seed, HashName("clutter")),
                                               options.shapes_per_scene, 1.2 * height)});
    const Pose world_from_left(down, Eigen::Vector3d(0.0, 0.0, 0.01 + height));
    const sim::Renderer renderer(scene, scenario.render);
    const sim::RadianceImage radiance =
        renderer.RenderOptics(camera, scenario.rig.left, world_from_left);
    const auto& e = scenario.exposure;
    const Image8 image = sim::ExposeImage(radiance, scenario.noise, e.exposure_us, e.gain_db,
                                          e.electrons_per_us, MixSeed(seed, HashName("noise")));
    for (std::size_t k = 0; k < kits.size(); ++k) {
      ClutterDetectorResult& out = result.detectors[k];
      const auto t0 = std::chrono::steady_clock::now();
      const markers::ImageDetections found = kits[k]->detector->Detect(image, camera);
      out.detect_seconds +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      ++out.images;
      out.rejected_candidates += static_cast<long long>(found.rejected.size());
      if (!found.markers.empty()) {
        ++out.images_with_detections;
        out.false_markers += static_cast<int>(found.markers.size());
        if (out.examples.size() < 10) {
          out.examples.push_back("scene " + std::to_string(s) + ": id " +
                                 std::to_string(found.markers.front().id));
        }
      }
    }
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

ExperimentReport FormatClutter(const ClutterResult& result, const ClutterOptions& options) {
  nlohmann::json rows = nlohmann::json::array();
  std::ostringstream md;
  md << "## marker-clutter: " << result.scenes << " marker-free scenes, " << result.width_px << "x"
     << result.height_px << ", " << options.shapes_per_scene << " primitives each, seed "
     << options.seed
     << "\n\n| type | images | images with detections | false markers | "
        "rejected candidates | detect ms/image |\n|---|---|---|---|---|---|\n";
  for (const auto& d : result.detectors) {
    const std::string name(markers::MarkerTypeName(d.type));
    const double ms = d.images > 0 ? 1000.0 * d.detect_seconds / d.images : 0.0;
    rows.push_back({{"type", name},
                    {"images", d.images},
                    {"images_with_detections", d.images_with_detections},
                    {"false_markers", d.false_markers},
                    {"rejected_candidates", d.rejected_candidates},
                    {"detect_ms_per_image", ms},
                    {"examples", d.examples}});
    char line[256];
    std::snprintf(line, sizeof(line), "| %s | %d | %d | %d | %lld | %.2f |\n", name.c_str(),
                  d.images, d.images_with_detections, d.false_markers, d.rejected_candidates, ms);
    md << line;
  }
  md << "\nTarget (issue 5): zero false markers for every detector.\n";
  const nlohmann::json root = {{"experiment", "marker-clutter"},
                               {"scenes", result.scenes},
                               {"resolution_px", {result.width_px, result.height_px}},
                               {"shapes_per_scene", options.shapes_per_scene},
                               {"seed", options.seed},
                               {"seconds", result.seconds},
                               {"detectors", rows}};
  return {root.dump(2) + "\n", md.str()};
}

}  // namespace waymark::experiments

// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Scenario: everything the simulator needs to build a workstation and its sensors, read from a
// JSON file whose schema is documented in docs/scenario.md (ScenarioSchemaMarkdown() generates
// the field table; a test keeps the document in sync). Defaults reproduce the thesis setup:
// Jai GO-5000-PGE cameras (2560 x 2048, 5 µm), 12.5 mm lenses at f/5.6 focused at 450 mm,
// the stereo pose of Table 9, the hand-eye pose of Table 34, the demo workstation.
//
// Frames and units: the simulator world is the workstation frame (table top is z = 0, z up).
// In the file, lengths are mm and angles degrees (poses as {"xyz_mm": [...], "abg_deg": [...]},
// thesis Euler angles R = Rx(a) Ry(b) Rz(g)); in this struct poses are Pose (metres) and other
// values carry their unit in the name.
//
// Errors: unknown fields and out-of-range values are rejected with the field path, all at once:
//   "demo.json: cameras.left.focal_length_mm: must be > 0, got -3".

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "engine/camera/camera_model.h"
#include "engine/geometry/pose.h"
#include "engine/pattern/boards.h"
#include "engine/pattern/planar_pattern.h"
#include "engine/sim/robot_options.h"

namespace waymark::sim {

struct CameraOptions {
  int width_px = 2560;                 // sensor columns
  int height_px = 2048;                // sensor rows
  double pixel_size_um = 5.0;          // pixel pitch, µm (square pixels)
  double focal_length_mm = 12.5;       // lens focal length, mm (fx = f / pixel size)
  double f_number = 5.6;               // aperture f-number
  double focus_distance_mm = 450.0;    // distance of the plane in focus, mm
  double principal_offset_x_px = 0.0;  // principal point minus sensor centre, px
  double principal_offset_y_px = 0.0;
  Distortion distortion;  // Brown–Conrady coefficients (normalized coordinates)

  // The true pinhole + distortion model of this camera.
  CameraModel Model() const;
  // Thin-lens circle of confusion (diameter, px) of a point at depth z_m (Eq. 12 with CoC).
  double BlurDiameterPx(double z_m) const;
  // Depth of field limits (m) for a circle of confusion of one pixel (thesis Eq. 12).
  double DepthOfFieldNearM() const;
  double DepthOfFieldFarM() const;
};

struct NoiseOptions {
  bool enabled = true;           // false: noiseless (still 8-bit quantised)
  double read_noise_dn = 2.0;    // σ of the read noise at 0 dB gain, DN
  bool shot_noise = true;        // Poisson photon noise
  double full_well_e = 10000.0;  // electrons that saturate the 8-bit range at 0 dB gain
  double black_level_dn = 4.0;   // offset added to every pixel, DN
};

struct ExposureOptions {
  double exposure_us = 5000.0;    // exposure time, µs
  double gain_db = 0.0;           // analogue gain, dB
  double electrons_per_us = 1.5;  // photo-electrons per µs from a white Lambertian surface
                                  // under unit irradiance
};

struct RenderOptions {
  int coarse_step_px = 2;         // corner lattice spacing where regions are uniform (1 or 2);
                                  // 2 may miss features narrower than ~3 px
  int edge_samples_per_axis = 6;  // refined pixels: N scanlines of N segments
  double agreement = 0.002;       // corner samples closer than this (radiance) skip refinement
  bool defocus = true;            // thin-lens blur per depth
  bool shadows = true;            // cast shadows of meshes
  int threads = 0;                // 0: all hardware threads
};

enum class LightKind { kDirectional, kPoint };

struct LightOptions {
  LightKind kind = LightKind::kDirectional;
  Eigen::Vector3d direction = Eigen::Vector3d(0.3, -0.2, 1.0).normalized();  // towards the light
  Eigen::Vector3d position_m = Eigen::Vector3d(0.0, 0.0, 1.0);  // point light position, world
  double intensity = 0.8;  // irradiance on a surface facing the light (point: at 1 m)
};

enum class PatternKind {
  kCalibrationPlate,
  kSquareMarker,
  kTestPattern,
  kUniform,
  kChessboard,
  kCharuco,
  kFpm,
  kAprilTag,  // AprilTag 3 tag of `family` (engine/pattern/baseline_markers.h)
  kAruco,     // OpenCV ArUco marker of `dictionary` (engine/pattern/baseline_markers.h)
  kQrcm,      // 3D QR-code marker (engine/pattern/qrcm_marker.h)
};

// The scenario file's name of a pattern kind ("calibration_plate", "square_marker", ...).
std::string PatternKindName(PatternKind kind);

struct PatternPlacement {
  std::string name = "pattern";  // unique within the scenario
  PatternKind kind = PatternKind::kUniform;
  Pose world_from_plane;                   // plane frame: pattern in z = 0, visible towards +z
  pattern::CalibrationPlateOptions plate;  // kind calibration_plate
  pattern::ChessboardOptions chessboard;   // kind chessboard
  pattern::CharucoOptions charuco;         // kind charuco
  // Marker kinds (square_marker, fpm, apriltag, aruco, qrcm): id in the kind's table (fpm:
  // 5..max id of the code table; apriltag: 0..586 for tag36h11; aruco: 0..size-1 of the
  // dictionary; qrcm: 0..kQrcmMaxId).
  int marker_id = 0;
  double marker_size_mm = 60.0;             // marker kinds: outer side of the dark square, mm
  double marker_tolerance_mm = 0.1;         // marker kinds: ± print tolerance, mm
  std::string family = "tag36h11";          // kind apriltag: the AprilTag family
  std::string dictionary = "DICT_6X6_250";  // kind aruco: the OpenCV ArUco dictionary
  double test_size_mm = 100.0;              // kind test_pattern: side, mm
  double size_x_mm = 100.0;                 // kind uniform: size, mm
  double size_y_mm = 100.0;
  double reflectance = 0.5;  // kind uniform
};

struct PartPlacement {
  std::string name = "part";
  std::string cad_model = "demo_part_cad.obj";    // the CAD model algorithms get (path)
  std::string real_model = "demo_part_real.obj";  // what the renderer draws (path)
  double metres_per_unit = 0.001;                 // file units (mm)
  Pose world_from_object;                         // true pose of the part
  double reflectance = 0.55;                      // Lambertian albedo
};

struct WorkstationOptions {
  double table_size_x_mm = 1200.0;  // table top, centred on the world origin, mm
  double table_size_y_mm = 800.0;
  double table_reflectance = 0.3;
  std::vector<PatternPlacement> patterns;
  std::vector<PartPlacement> parts;
};

struct RigOptions {
  CameraOptions left;
  CameraOptions right;
  Pose left_from_right;     // Table 9 (^{c1}T_{c2}): the right camera in the left frame
  Pose flange_from_camera;  // hand-eye; inverse of Table 34's ^cT_f
};

struct Scenario {
  std::uint64_t seed = 1;  // everything random derives from it
  RigOptions rig;
  NoiseOptions noise;
  ExposureOptions exposure;
  RenderOptions render;
  std::vector<LightOptions> lights;  // default: one directional light
  double ambient = 0.3;              // ambient irradiance
  WorkstationOptions workstation;
  Pose world_from_camera_view;  // left camera pose used when no robot pose is given
  Pose world_from_base;         // nominal docking pose of the robot base
  RobotErrorOptions robot;
  DockingOptions docking;
  // Folder that relative model paths are resolved against (the scenario file's folder).
  std::filesystem::path base_directory;

  Pose right_from_left() const { return rig.left_from_right.inverse(); }
  std::filesystem::path ResolvePath(const std::string& file) const;
};

// The thesis setup with the demo workstation (what an empty "{}" file gives).
Scenario DefaultScenario();

// Every problem at once, each "field.path: rule, got value".
std::vector<std::string> ValidateScenario(const Scenario& scenario);

// Throws std::invalid_argument listing every problem ("source: field: ...") for unknown
// fields, wrong types and values out of range; EnvironmentError when the file cannot be read.
Scenario ParseScenario(const std::string& json_text, const std::string& source_name,
                       const std::filesystem::path& base_directory);
Scenario LoadScenario(const std::filesystem::path& path);
// The complete scenario (every field) as JSON; parsing it gives the same scenario.
std::string ScenarioToJson(const Scenario& scenario);

// Markdown table of every field: path, default, unit, meaning (docs/scenario.md embeds it).
std::string ScenarioSchemaMarkdown();

// Renders smaller images of the same view: sets both cameras to width x height and scales the
// pixel size (so the field of view, focal length in mm and distortion stay). The aspect ratio
// must stay within 1 %.
void SetResolution(Scenario& scenario, int width_px, int height_px);

}  // namespace waymark::sim

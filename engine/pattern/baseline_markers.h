// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The printed AprilTag 3 and OpenCV ArUco markers (the comparison baselines of the 3D markers) as
// vector patterns, built from the families' own bit tables: libapriltag's tag36h11 table and
// OpenCV's predefined ArUco dictionaries. They live here, below the simulator and the detectors
// (engine/markers), so the simulator renders exactly what the libraries decode without depending
// on the detectors.
//
// Frame and units: marker frame, origin at the centre, x right and y up on the printed sheet,
// z out of it, metres (sizes in the arguments: mm). Feature points "corner_0".."corner_3": the
// corners of the black border, counter-clockwise from (-x, -y); the marker size is the side of
// that black border (the usual AprilTag "tag size", ArUco's marker length).

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/pattern/planar_pattern.h"

namespace waymark::pattern {

// AprilTag families whose tables are built in (the AprilTag detector reads the same ones).
enum class AprilTagFamily { kTag36h11 };

// "tag36h11"; ParseAprilTagFamily is the inverse (nullopt for any other name).
std::string_view AprilTagFamilyName(AprilTagFamily family);
std::optional<AprilTagFamily> ParseAprilTagFamily(std::string_view name);
// Every family name, for messages ("tag36h11").
std::vector<std::string> AprilTagFamilyNames();
// Number of ids of a family (valid ids 0..count-1).
int AprilTagFamilySize(AprilTagFamily family);
// Number of ids of tag36h11 (587).
int AprilTag36h11Count();

// The printed tag36h11 tag `id`: black border of side size_mm inside a one-cell white ring,
// cells from libapriltag's family table. Throws std::invalid_argument for an id outside
// 0..AprilTag36h11Count()-1 or a size <= 0.
PlanarPattern MakeAprilTagPattern(int id, double size_mm, double tolerance_mm, std::uint64_t seed);

// The ArUco dictionaries the ArUco detector supports (OpenCV 4.6 predefined dictionaries).
enum class ArucoDictionary { k4x4_50, k5x5_100, k6x6_250 };

// OpenCV's names: "DICT_4X4_50", "DICT_5X5_100", "DICT_6X6_250"; ParseArucoDictionary is the
// inverse (nullopt for any other name).
std::string_view ArucoDictionaryName(ArucoDictionary dictionary);
std::optional<ArucoDictionary> ParseArucoDictionary(std::string_view name);
std::vector<std::string> SupportedArucoDictionaryNames();
// Number of ids of a dictionary (valid ids 0..count-1).
int ArucoDictionarySize(ArucoDictionary dictionary);

// The printed ArUco marker `id`: black border of side size_mm (one border cell around the code
// cells), on a white quiet zone of two cells. Throws std::invalid_argument for an id outside
// the dictionary or a size <= 0.
PlanarPattern MakeArucoPattern(ArucoDictionary dictionary, int id, double size_mm,
                               double tolerance_mm, std::uint64_t seed);

}  // namespace waymark::pattern

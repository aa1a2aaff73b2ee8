// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Helpers shared by the store's tests: temporary directories, seeded sample records and exact
// comparisons (the store keeps doubles bit for bit, so round trips compare with ==).

#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "engine/store/store.h"

namespace waymark::store::testing {

// A fresh directory under the system temp dir, removed with its content on destruction.
class TempDir {
 public:
  TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

Pose RandomPose(std::mt19937_64& rng, Frame target = Frame::Unspecified(),
                Frame source = Frame::Unspecified());
std::vector<std::uint8_t> RandomBytes(std::mt19937_64& rng, std::size_t size);

// A workstation, a CAD model and `marker_count` markers (type "artm-m", codes 1..n).
struct SampleSetup {
  WorkstationId workstation;
  CadModelId model;
  std::vector<MarkerId> markers;
  std::vector<std::int64_t> codes;
};
SampleSetup AddSampleSetup(Store& store, int marker_count, const std::string& name);

// An M2O map with `observation_count` observations spread over `view_count` views; every
// seventh is rejected with a reason; view v refers to images[v] when images is not empty.
MapRecord MakeSampleMap(const SampleSetup& setup, std::mt19937_64& rng, int view_count,
                        int observation_count, const std::vector<ImageHash>& images = {});

// The fields of schema 2 on a sample map (MakeSampleMap stays as the v1 fixture made it):
// method joint with a covariance per relation and a view-mean relation beside each, grab
// indices, rejection rules, technician notes, right images (images[view + 1] when given).
void AddSchema2Fields(MapRecord& map, std::mt19937_64& rng,
                      const std::vector<ImageHash>& images = {});

StereoCalibrationRecord MakeStereoCalibration(CameraRigId rig, std::mt19937_64& rng, int view_count,
                                              TimePoint created);
HandEyeCalibrationRecord MakeHandEyeCalibration(RobotId robot, CameraRigId rig,
                                                std::mt19937_64& rng, int view_count,
                                                TimePoint created);

void ExpectSamePose(const Pose& expected, const Pose& actual, const std::string& what);
// Everything but ids assigned by the store; markers compared in marker-id order.
void ExpectSameMap(const MapRecord& expected, const MapRecord& actual);
void ExpectSameStereo(const StereoCalibrationRecord& expected,
                      const StereoCalibrationRecord& actual);
void ExpectSameHandEye(const HandEyeCalibrationRecord& expected,
                       const HandEyeCalibrationRecord& actual);

// Runs SQL on the file with a raw sqlite3 connection (for damaging or inspecting databases).
void ExecuteRaw(const std::filesystem::path& database, const std::string& sql);
std::int64_t QueryRawInteger(const std::filesystem::path& database, const std::string& sql);
std::vector<std::uint8_t> ReadFileBytes(const std::filesystem::path& file);

}  // namespace waymark::store::testing

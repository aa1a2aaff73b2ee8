// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// CameraPair: the device interface of a synchronised stereo pair (software trigger). Implemented
// by SimulatedCameraPair (engine/sim) and, later, by the Aravis GigE Vision backend. Failures of
// the device throw waymark::EnvironmentError (kind kCamera); a grab that times out is a failure.

#include <string>

#include "engine/camera/frame_pair.h"

namespace waymark {

enum class CameraPairState { kClosed, kOpen, kError };

struct CameraPairStatus {
  CameraPairState state = CameraPairState::kClosed;
  std::string description;  // "simulated: Jai GO-5000-PGE x2", serials, address
  std::string last_error;   // plain text; empty when fine
};

class CameraPair {
 public:
  virtual ~CameraPair() = default;

  virtual void Open() = 0;
  virtual void Close() = 0;
  virtual CameraPairStatus Status() const = 0;

  // Triggers both cameras together and returns the pair. Throws EnvironmentError when the pair is
  // not open or the grab fails.
  virtual FramePair Grab() = 0;

  virtual void SetExposureUs(double exposure_us) = 0;
  virtual double ExposureUs() const = 0;
  virtual void SetGainDb(double gain_db) = 0;
  virtual double GainDb() const = 0;

  // Image size of each camera, pixels.
  virtual int Width() const = 0;
  virtual int Height() const = 0;
};

}  // namespace waymark

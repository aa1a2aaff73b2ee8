// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// CalibrationPage (technician): the two calibrations of the camera pair, each on its own tab —
// StereoCalibrationPage (intrinsics and right_from_left from plate views, with the live pair) and
// HandEyeCalibrationPage (flange_from_camera from robot poses and plate views). The wizards that
// run them arrive with the calibration sessions; until then the pages say what they will do.

#include <QWidget>

class QTabWidget;

namespace waymark::widgets {

class LiveFrameSource;
class StereoCameraView;

class StereoCalibrationPage : public QWidget {
  Q_OBJECT

 public:
  explicit StereoCalibrationPage(QWidget* parent = nullptr);
  void setFrameSource(LiveFrameSource* source);
  StereoCameraView* cameraView() const { return camera_view_; }

 private:
  StereoCameraView* camera_view_ = nullptr;
};

class HandEyeCalibrationPage : public QWidget {
  Q_OBJECT

 public:
  explicit HandEyeCalibrationPage(QWidget* parent = nullptr);
};

class CalibrationPage : public QWidget {
  Q_OBJECT

 public:
  explicit CalibrationPage(QWidget* parent = nullptr);
  StereoCalibrationPage* stereoPage() const { return stereo_; }
  HandEyeCalibrationPage* handEyePage() const { return hand_eye_; }
  QTabWidget* tabs() const { return tabs_; }

 private:
  QTabWidget* tabs_ = nullptr;
  StereoCalibrationPage* stereo_ = nullptr;
  HandEyeCalibrationPage* hand_eye_ = nullptr;
};

}  // namespace waymark::widgets

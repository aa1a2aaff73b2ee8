// SPDX-License-Identifier: GPL-3.0-or-later
#include "widgets/pages/calibration_page.h"

#include <QLabel>
#include <QTabWidget>
#include <QVBoxLayout>

#include "widgets/camera_view/stereo_camera_view.h"
#include "widgets/pages/planned_notice.h"

namespace waymark::widgets {

StereoCalibrationPage::StereoCalibrationPage(QWidget* parent) : QWidget(parent) {
  setObjectName(QStringLiteral("stereoCalibrationPage"));
  camera_view_ = new StereoCameraView(this);
  camera_view_->setObjectName(QStringLiteral("stereoCalibrationCameraView"));
  auto* layout = new QVBoxLayout(this);
  layout->addWidget(MakePlannedNotice(
      tr("Stereo calibration — coming with the calibration wizard"),
      tr("This page will guide you through capturing views of the calibration plate with both "
         "cameras: where to hold the plate next, which views were accepted or rejected and why, "
         "and finally the reprojection error (px) and the baseline (mm) with a plain verdict "
         "whether the calibration is good enough. Until then it shows the live camera pair."),
      this));
  layout->addWidget(camera_view_, 1);
}

void StereoCalibrationPage::setFrameSource(LiveFrameSource* source) {
  camera_view_->setSource(source);
}

HandEyeCalibrationPage::HandEyeCalibrationPage(QWidget* parent) : QWidget(parent) {
  setObjectName(QStringLiteral("handEyeCalibrationPage"));
  auto* layout = new QVBoxLayout(this);
  layout->addWidget(MakePlannedNotice(
      tr("Hand-eye calibration — coming with the calibration wizard"),
      tr("This page will move the robot through a set of poses around the calibration plate, "
         "capture the plate in each, and compute where the camera sits on the flange "
         "(flange_from_camera). It will show the residuals per pose in mm and degrees, the "
         "poses it rejected and why, and the history of earlier hand-eye calibrations."),
      this));
  layout->addStretch(1);
}

CalibrationPage::CalibrationPage(QWidget* parent) : QWidget(parent) {
  setObjectName(QStringLiteral("calibrationPage"));
  tabs_ = new QTabWidget(this);
  stereo_ = new StereoCalibrationPage(tabs_);
  hand_eye_ = new HandEyeCalibrationPage(tabs_);
  tabs_->addTab(stereo_, tr("Stereo pair"));
  tabs_->addTab(hand_eye_, tr("Hand-eye"));
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->addWidget(tabs_);
}

}  // namespace waymark::widgets

// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// View3dWidget: a QOpenGLWidget that hosts a VTK 9.1 render window (vtkGenericOpenGLRenderWindow)
// in a Qt6 application. Debian's VTK Qt module is built for Qt5, so this is our own small host
// (DESIGN.md, "Testing environment facts"): VTK renders into its own framebuffer in paintGL and
// the result is blitted into the widget's defaultFramebufferObject(). Mouse input goes to a
// vtkGenericRenderWindowInteractor with a trackball-camera style (left drag: orbit, middle or
// shift+left: pan, right drag or wheel: zoom). Rendering happens on demand only: requests are
// batched into one paintGL per event-loop pass. The widget survives the loss of its GL context
// (re-parenting into another window) by releasing and re-creating VTK's GL resources.
// Scene content lives in scene(); VTK types stay behind the pimpl.

#include <Eigen/Core>
#include <QOpenGLWidget>
#include <QPointF>
#include <QString>
#include <memory>
#include <optional>

namespace waymark::widgets::view3d {

class CellScene;

// The surface format VTK needs (OpenGL 3.2 core, no multisampling). Call before constructing
// QApplication so every context Qt creates shares the same format.
void SetDefaultSurfaceFormat();

class View3dWidget : public QOpenGLWidget {
  Q_OBJECT

 public:
  // The VTK camera, world frame, metres.
  struct CameraState {
    Eigen::Vector3d position = Eigen::Vector3d::Zero();
    Eigen::Vector3d focal_point = Eigen::Vector3d::Zero();
    Eigen::Vector3d view_up = Eigen::Vector3d::UnitZ();
  };

  explicit View3dWidget(QWidget* parent = nullptr);
  ~View3dWidget() override;

  CellScene& scene();

  // Asks for a render; several requests before the next paint give one render.
  void requestRender();
  // Looks at everything shown from above the front-right corner.
  void resetView();
  // Rotates the camera about the focal point (azimuth about view-up, then elevation), degrees.
  void orbit(double azimuth_deg, double elevation_deg);

  CameraState cameraState() const;
  void setCameraState(const CameraState& state);

  // Where a world point appears in widget coordinates (logical pixels, origin top-left), with the
  // camera of the last render; nullopt when it is behind the camera.
  std::optional<QPointF> projectToWidget(const Eigen::Vector3d& p_in_world) const;

  // Diagnostics: renders done, duration of the last VTK render (ms), GL renderer string, whether
  // VTK renders multisampled, how often the GL context was (re)initialised.
  int renderCount() const;
  double lastRenderMs() const;
  QString glRenderer() const;
  bool multisampling() const;
  int contextInitializations() const;

 signals:
  void rendered(int render_count);

 protected:
  void initializeGL() override;
  void resizeGL(int width, int height) override;
  void paintGL() override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void wheelEvent(QWheelEvent* event) override;
  void enterEvent(QEnterEvent* event) override;
  void leaveEvent(QEvent* event) override;

 private:
  void releaseGraphics();
  void updateVtkSize();

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace waymark::widgets::view3d

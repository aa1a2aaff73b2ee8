// SPDX-License-Identifier: GPL-3.0-or-later
// The 3D view really renders through VTK inside Qt6: the CAD part's colour appears in the
// widget's framebuffer around the part's projected position (and not in the far corners), a
// simulated mouse drag orbits the VTK camera, the wheel zooms, render requests are batched, and
// the view renders again after moving to another window (new GL context).

#include <QMouseEvent>
#include <QVBoxLayout>
#include <QWheelEvent>

#include "app/common/demo_workstation.h"
#include "app/gui/demo_cell_scene.h"
#include "gui_test_support.h"
#include "widgets/view3d/cell_scene.h"
#include "widgets/view3d/view3d_widget.h"

using waymark::widgets::view3d::View3dWidget;

namespace {

// The demo part is orange (0.95, 0.5, 0.1): shading scales all channels alike, so the ratios
// stay while nothing else in the cell (grey table and markers, blue robot, yellow/pink frustums,
// red/green/blue axes, green path) has them.
bool IsPartColour(QRgb c) {
  const int r = qRed(c);
  const int g = qGreen(c);
  const int b = qBlue(c);
  return r >= 60 && g >= r * 0.35 && g <= r * 0.7 && b <= g * 0.45;
}

int CountPartPixels(const QImage& image, const QPointF& centre, double radius) {
  int count = 0;
  for (int y = static_cast<int>(centre.y() - radius); y <= centre.y() + radius; ++y) {
    for (int x = static_cast<int>(centre.x() - radius); x <= centre.x() + radius; ++x) {
      if (x < 0 || y < 0 || x >= image.width() || y >= image.height()) continue;
      if (std::hypot(x - centre.x(), y - centre.y()) > radius) continue;
      if (IsPartColour(image.pixel(x, y))) ++count;
    }
  }
  return count;
}

waymark::app::DemoWorkstation Demo() {
  return waymark::app::LoadDemoWorkstation(waymark::app::ResourceDirectory() / "demo" /
                                           "workstation.json");
}

void WaitForRender(View3dWidget& view, int after_count) {
  QTRY_VERIFY_WITH_TIMEOUT(view.renderCount() > after_count, 10000);
}

double Distance(const View3dWidget::CameraState& s) { return (s.position - s.focal_point).norm(); }

void SendMouse(QWidget* target, QEvent::Type type, QPointF position, Qt::MouseButton button,
               Qt::MouseButtons buttons, Qt::KeyboardModifiers modifiers = Qt::NoModifier) {
  QMouseEvent event(type, position, target->mapToGlobal(position), button, buttons, modifiers);
  QApplication::sendEvent(target, &event);
}

}  // namespace

class View3dTest : public QObject {
  Q_OBJECT

 private slots:
  void rendersThePartWhereItProjects() {
    QCOMPARE(QGuiApplication::platformName(), QStringLiteral("xcb"));
    View3dWidget view;
    view.resize(800, 600);
    const auto ws = Demo();
    view.scene().SetCell(waymark::gui::BuildDemoCellSnapshot(ws));
    view.resetView();
    view.show();
    QVERIFY(QTest::qWaitForWindowExposed(&view));
    WaitForRender(view, 0);
    const QImage image = view.grabFramebuffer();
    QVERIFY(!image.isNull());
    waymark::gui_test::SaveArtifact(
        image, QStringLiteral("view3d_demo_cell_dpr%1.png").arg(view.devicePixelRatioF()));
    qInfo("GL renderer: %s, multisampling %s, last VTK render %.1f ms",
          qPrintable(view.glRenderer()), view.multisampling() ? "on" : "off", view.lastRenderMs());
    if (view.glRenderer().contains(QStringLiteral("llvmpipe"))) QVERIFY(!view.multisampling());

    const auto centre = view.projectToWidget(waymark::gui::DemoPartCentreInWorld(ws));
    QVERIFY(centre.has_value());
    const double dpr = view.devicePixelRatioF();
    const QPointF centre_px = *centre * dpr;
    QVERIFY(QRectF(0, 0, image.width(), image.height()).contains(centre_px));
    const int near = CountPartPixels(image, centre_px, 15.0 * dpr);
    qInfo("part pixels within 15 px of the projected centre: %d", near);
    QVERIFY2(near >= 40, qPrintable(QStringLiteral("only %1 part-coloured pixels").arg(near)));
    // HiDPI (QT_SCALE_FACTOR=2 run): VTK renders at device resolution, not upscaled.
    QCOMPARE(image.size(), view.size() * dpr);
    // Nowhere near the corners (the part is small and in the middle).
    for (const QPointF& corner :
         {QPointF(40, 40), QPointF(image.width() - 40.0, 40), QPointF(40, image.height() - 40.0),
          QPointF(image.width() - 40.0, image.height() - 40.0)}) {
      QCOMPARE(CountPartPixels(image, corner, 30.0), 0);
    }
    const auto counts = view.scene().Counts();
    QCOMPARE(counts.part, 1);
    QCOMPARE(counts.markers, static_cast<int>(ws.markers.size()));
    QCOMPARE(counts.cameras, 2);
    QVERIFY(counts.robot >= 2);
  }

  void hiddenPartLeavesNoColour() {
    // The same check fails when the part is removed: the colour test can fail.
    View3dWidget view;
    view.resize(800, 600);
    const auto ws = Demo();
    auto cell = waymark::gui::BuildDemoCellSnapshot(ws);
    cell.part.triangles.clear();
    view.scene().SetCell(cell);
    view.resetView();
    view.show();
    QVERIFY(QTest::qWaitForWindowExposed(&view));
    WaitForRender(view, 0);
    const QImage image = view.grabFramebuffer();
    const auto centre = view.projectToWidget(waymark::gui::DemoPartCentreInWorld(ws));
    QVERIFY(centre.has_value());
    QCOMPARE(CountPartPixels(image, *centre * view.devicePixelRatioF(), 15.0), 0);
    QCOMPARE(view.scene().Counts().part, 0);
  }

  void mouseDragOrbitsTheCamera() {
    View3dWidget view;
    view.resize(640, 480);
    view.scene().SetCell(waymark::gui::BuildDemoCellSnapshot(Demo()));
    view.resetView();
    view.show();
    QVERIFY(QTest::qWaitForWindowExposed(&view));
    WaitForRender(view, 0);
    const View3dWidget::CameraState before = view.cameraState();
    const int renders = view.renderCount();
    const QImage image_before = view.grabFramebuffer();

    QPointF p(320, 240);
    SendMouse(&view, QEvent::MouseButtonPress, p, Qt::LeftButton, Qt::LeftButton);
    for (int i = 0; i < 10; ++i) {
      p += QPointF(12, 3);
      SendMouse(&view, QEvent::MouseMove, p, Qt::NoButton, Qt::LeftButton);
    }
    SendMouse(&view, QEvent::MouseButtonRelease, p, Qt::LeftButton, Qt::NoButton);
    WaitForRender(view, renders);

    const View3dWidget::CameraState after = view.cameraState();
    const double moved = (after.position - before.position).norm();
    qInfo("camera moved %.3f m after a 120 px drag", moved);
    QVERIFY(moved > 0.05 * Distance(before));
    // An orbit keeps the focal point and the distance to it.
    QVERIFY((after.focal_point - before.focal_point).norm() < 1e-9);
    QVERIFY(std::abs(Distance(after) - Distance(before)) < 1e-6 * Distance(before));
    QVERIFY(view.grabFramebuffer() != image_before);
  }

  void shiftDragPansAndResetRestores() {
    View3dWidget view;
    view.resize(640, 480);
    view.scene().SetCell(waymark::gui::BuildDemoCellSnapshot(Demo()));
    view.resetView();
    view.show();
    QVERIFY(QTest::qWaitForWindowExposed(&view));
    const View3dWidget::CameraState home = view.cameraState();
    QPointF p(320, 240);
    SendMouse(&view, QEvent::MouseButtonPress, p, Qt::LeftButton, Qt::LeftButton,
              Qt::ShiftModifier);
    for (int i = 0; i < 5; ++i) {
      p += QPointF(15, 0);
      SendMouse(&view, QEvent::MouseMove, p, Qt::NoButton, Qt::LeftButton, Qt::ShiftModifier);
    }
    SendMouse(&view, QEvent::MouseButtonRelease, p, Qt::LeftButton, Qt::NoButton,
              Qt::ShiftModifier);
    const View3dWidget::CameraState panned = view.cameraState();
    // A pan moves focal point and position together.
    const Eigen::Vector3d shift = panned.focal_point - home.focal_point;
    QVERIFY(shift.norm() > 0.01);
    QVERIFY(((panned.position - home.position) - shift).norm() < 1e-6);
    view.resetView();
    const View3dWidget::CameraState reset = view.cameraState();
    QVERIFY((reset.position - home.position).norm() < 1e-9);
    QVERIFY((reset.focal_point - home.focal_point).norm() < 1e-9);
  }

  void markerShowsItsPatternTheRightWayUp() {
    // One 0.4 m marker seen from straight above, image top = +y: the pattern's top-left quadrant
    // is black, the rest white (Image8 row 0 = the marker's +y edge, column 0 = its -x edge).
    View3dWidget view;
    view.resize(400, 400);
    waymark::widgets::view3d::MarkersSnapshot markers;
    waymark::widgets::view3d::MarkerQuad marker;
    marker.size_m = 0.4;
    marker.pattern = waymark::Image8(32, 32, 255);
    for (int y = 0; y < 16; ++y) {
      for (int x = 0; x < 16; ++x) marker.pattern.at(x, y) = 0;
    }
    markers.markers.push_back(marker);
    view.scene().SetMarkers(markers);
    View3dWidget::CameraState top;
    top.position = Eigen::Vector3d(0.0, 0.0, 1.5);
    top.focal_point = Eigen::Vector3d::Zero();
    top.view_up = Eigen::Vector3d::UnitY();
    view.setCameraState(top);
    view.show();
    QVERIFY(QTest::qWaitForWindowExposed(&view));
    WaitForRender(view, 0);
    const QImage image = view.grabFramebuffer();
    const double dpr = view.devicePixelRatioF();
    const auto grey_at = [&](double x, double y) {
      const auto p = view.projectToWidget(Eigen::Vector3d(x, y, 0.0));
      return qGray(image.pixel((*p * dpr).toPoint()));
    };
    QVERIFY(grey_at(-0.1, 0.1) < 30);    // top-left: black
    QVERIFY(grey_at(0.1, 0.1) > 225);    // top-right: white
    QVERIFY(grey_at(-0.1, -0.1) > 225);  // bottom-left: white
    QVERIFY(grey_at(0.1, -0.1) > 225);   // bottom-right: white
  }

  void wheelZoomsIn() {
    View3dWidget view;
    view.resize(640, 480);
    view.scene().SetCell(waymark::gui::BuildDemoCellSnapshot(Demo()));
    view.resetView();
    view.show();
    QVERIFY(QTest::qWaitForWindowExposed(&view));
    const double before = Distance(view.cameraState());
    const QPointF p(320, 240);
    QWheelEvent wheel(p, view.mapToGlobal(p), QPoint(), QPoint(0, 120), Qt::NoButton,
                      Qt::NoModifier, Qt::NoScrollPhase, false);
    QApplication::sendEvent(&view, &wheel);
    QVERIFY(Distance(view.cameraState()) < 0.95 * before);
  }

  void renderRequestsAreBatched() {
    View3dWidget view;
    view.resize(320, 240);
    view.scene().SetCell(waymark::gui::BuildDemoCellSnapshot(Demo()));
    view.show();
    QVERIFY(QTest::qWaitForWindowExposed(&view));
    WaitForRender(view, 0);
    QTest::qWait(100);
    const int renders = view.renderCount();
    for (int i = 0; i < 20; ++i) {
      view.orbit(1.0, 0.0);  // each one requests a render
    }
    WaitForRender(view, renders);
    QTest::qWait(200);
    QCOMPARE(view.renderCount(), renders + 1);
    // Nothing requested: no render (a repaint only blits the last frame).
    view.repaint();
    QTest::qWait(100);
    QCOMPARE(view.renderCount(), renders + 1);
  }

  void rendersAgainAfterMovingToAnotherWindow() {
    const auto ws = Demo();
    QWidget first;
    auto* first_layout = new QVBoxLayout(&first);
    auto* view = new View3dWidget(&first);
    first_layout->addWidget(view);
    first.resize(640, 480);
    view->scene().SetCell(waymark::gui::BuildDemoCellSnapshot(ws));
    view->resetView();
    first.show();
    QVERIFY(QTest::qWaitForWindowExposed(&first));
    WaitForRender(*view, 0);
    const int initialisations = view->contextInitializations();
    QCOMPARE(initialisations, 1);

    QWidget second;
    auto* second_layout = new QVBoxLayout(&second);
    second.resize(700, 500);
    second.show();
    QVERIFY(QTest::qWaitForWindowExposed(&second));
    const int renders = view->renderCount();
    second_layout->addWidget(view);  // re-parents: the GL context is replaced
    view->show();
    QTRY_VERIFY_WITH_TIMEOUT(view->contextInitializations() > initialisations, 10000);
    const QImage image = view->grabFramebuffer();
    QVERIFY(view->renderCount() > renders);
    const auto centre = view->projectToWidget(waymark::gui::DemoPartCentreInWorld(ws));
    QVERIFY(centre.has_value());
    const int near = CountPartPixels(image, *centre * view->devicePixelRatioF(), 15.0);
    QVERIFY2(near >= 40, qPrintable(QStringLiteral("only %1 part-coloured pixels").arg(near)));
  }
};

WAYMARK_GUI_TEST_MAIN(View3dTest)
#include "view3d_test.moc"

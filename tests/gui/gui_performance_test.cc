// SPDX-License-Identifier: GPL-3.0-or-later
// Measured, not asserted (issue 8 targets, reported in the closing note):
//  - 3D view: frames per second while orbiting the demo cell with simulated mouse drags, each
//    frame a full VTK render plus blit and Qt composition, under Xvfb/llvmpipe (goal >= 20 fps);
//  - camera view: pairs shown per second for 2 x 5 MP (2560 x 2048) images from the test-pattern
//    pair, and the longest stall of the GUI thread meanwhile (goal >= 10 fps, no blocking).
// The only assertions are that something was measured at all.

#include <QElapsedTimer>
#include <QMouseEvent>
#include <QTimer>

#include "app/common/demo_workstation.h"
#include "app/gui/demo_cell_scene.h"
#include "gui_test_support.h"
#include "widgets/camera_view/image_view.h"
#include "widgets/camera_view/live_frame_source.h"
#include "widgets/camera_view/pattern_camera_pair.h"
#include "widgets/camera_view/stereo_camera_view.h"
#include "widgets/view3d/cell_scene.h"
#include "widgets/view3d/view3d_widget.h"

using waymark::widgets::view3d::View3dWidget;
using StereoCameraViewSide = waymark::widgets::StereoCameraView::Side;

namespace {

// Longest gap between ticks of a fast timer on the GUI thread: how long it was blocked.
class StallMeter {
 public:
  StallMeter() {
    QObject::connect(&timer_, &QTimer::timeout, [this] {
      if (clock_.isValid()) max_gap_ms_ = std::max(max_gap_ms_, clock_.nsecsElapsed() / 1e6);
      clock_.restart();
    });
    timer_.start(5);
  }
  double MaxGapMs() const { return max_gap_ms_; }

 private:
  QTimer timer_;
  QElapsedTimer clock_;
  double max_gap_ms_ = 0.0;
};

void Drag(QWidget* target, QEvent::Type type, QPointF p, Qt::MouseButton button,
          Qt::MouseButtons buttons) {
  QMouseEvent event(type, p, target->mapToGlobal(p), button, buttons, Qt::NoModifier);
  QApplication::sendEvent(target, &event);
}

}  // namespace

class GuiPerformanceTest : public QObject {
  Q_OBJECT

 private slots:
  void view3dOrbitFps() {
    View3dWidget view;
    view.resize(1000, 700);
    view.scene().SetCell(waymark::gui::BuildDemoCellSnapshot(waymark::app::LoadDemoWorkstation(
        waymark::app::ResourceDirectory() / "demo" / "workstation.json")));
    view.resetView();
    view.show();
    QVERIFY(QTest::qWaitForWindowExposed(&view));
    QTRY_VERIFY_WITH_TIMEOUT(view.renderCount() > 0, 10000);
    QTest::qWait(200);

    constexpr int kFrames = 120;
    QPointF p(300, 350);
    Drag(&view, QEvent::MouseButtonPress, p, Qt::LeftButton, Qt::LeftButton);
    double vtk_ms = 0.0;
    QElapsedTimer clock;
    clock.start();
    for (int frame = 0; frame < kFrames; ++frame) {
      const int before = view.renderCount();
      p += QPointF(4, frame % 20 < 10 ? 1 : -1);  // 4 px per frame: a steady orbit
      Drag(&view, QEvent::MouseMove, p, Qt::NoButton, Qt::LeftButton);
      while (view.renderCount() == before) {
        QCoreApplication::processEvents(QEventLoop::AllEvents, 50);
      }
      vtk_ms += view.lastRenderMs();
    }
    const double seconds = clock.nsecsElapsed() / 1e9;
    Drag(&view, QEvent::MouseButtonRelease, p, Qt::LeftButton, Qt::NoButton);
    const double fps = kFrames / seconds;
    qInfo(
        "MEASURED view3d orbit: %d frames in %.2f s = %.1f fps at %dx%d px (VTK render %.1f ms "
        "mean of the frame), renderer %s, multisampling %s",
        kFrames, seconds, fps, view.width(), view.height(), vtk_ms / kFrames,
        qPrintable(view.glRenderer()), view.multisampling() ? "on" : "off");
    QVERIFY(fps > 0.0);
  }

  void cameraView5MpPairs_data() {
    QTest::addColumn<double>("max_rate_hz");
    QTest::newRow("pair as fast as it draws") << 0.0;
    QTest::newRow("pair at 25 Hz (camera rate)") << 25.0;
  }

  void cameraView5MpPairs() {
    QFETCH(double, max_rate_hz);
    waymark::widgets::PatternCameraPairOptions options;  // 2560 x 2048, the thesis camera
    options.max_rate_hz = max_rate_hz;
    auto pair = std::make_shared<waymark::widgets::PatternCameraPair>(options);
    waymark::widgets::LiveFrameSource source(pair);
    waymark::widgets::StereoCameraView view;
    view.resize(1300, 560);
    view.setSource(&source);
    view.show();
    QVERIFY(QTest::qWaitForWindowExposed(&view));
    QTRY_VERIFY_WITH_TIMEOUT(view.framesShown() >= 3, 20000);

    double grab_ms = 0.0;
    double scale_ms = 0.0;
    int samples = 0;
    QObject::connect(&source, &waymark::widgets::LiveFrameSource::frameReady,
                     [&](const waymark::widgets::DisplayFramePair& frame) {
                       grab_ms += frame.grab_ms;
                       scale_ms += frame.scale_ms;
                       ++samples;
                     });
    const auto counters_before = source.counters();
    const std::uint64_t shown_before = view.framesShown();
    waymark::widgets::ImageView* views[2] = {view.imageView(StereoCameraViewSide::kLeft),
                                             view.imageView(StereoCameraViewSide::kRight)};
    double paint_ms_before = views[0]->totalPaintMs() + views[1]->totalPaintMs();
    const int paints_before = views[0]->paintCount() + views[1]->paintCount();
    StallMeter stall;
    QElapsedTimer clock;
    clock.start();
    QTest::qWait(5000);
    const double seconds = clock.nsecsElapsed() / 1e9;
    const auto counters = source.counters();
    const double fps = (view.framesShown() - shown_before) / seconds;
    const double paint_ms = views[0]->totalPaintMs() + views[1]->totalPaintMs() - paint_ms_before;
    const int paints = views[0]->paintCount() + views[1]->paintCount() - paints_before;
    qInfo(
        "MEASURED camera view GUI-thread painting: %d image paints, %.1f ms each on average, "
        "%.1f %% of the wall time",
        paints, paints > 0 ? paint_ms / paints : 0.0, 100.0 * paint_ms / (seconds * 1000.0));
    qInfo(
        "MEASURED camera view 2 x %dx%d: %.1f pairs/s shown over %.1f s; grabbed %.1f/s, "
        "dropped %llu; grab %.1f ms, display scaling %.1f ms per pair (worker threads); longest "
        "GUI-thread stall %.1f ms",
        options.width, options.height, fps, seconds,
        (counters.grabbed - counters_before.grabbed) / seconds,
        static_cast<unsigned long long>(counters.dropped - counters_before.dropped),
        samples > 0 ? grab_ms / samples : 0.0, samples > 0 ? scale_ms / samples : 0.0,
        stall.MaxGapMs());
    QVERIFY(view.framesShown() > shown_before);
  }
};

WAYMARK_GUI_TEST_MAIN(GuiPerformanceTest)
#include "gui_performance_test.moc"

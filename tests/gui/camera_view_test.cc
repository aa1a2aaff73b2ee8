// SPDX-License-Identifier: GPL-3.0-or-later
// The live stereo camera view on the test-pattern stand-in pair: both images appear and are not
// uniform, overlays are drawn where asked (in image pixels), the grey value under the cursor is
// the camera's, and zooming keeps the pixel under the cursor in place and shows raw pixels.

#include <QSignalSpy>
#include <QWheelEvent>

#include "engine/sim/scenario.h"
#include "engine/sim/simulated_camera_pair.h"
#include "gui_test_support.h"
#include "widgets/camera_view/image_view.h"
#include "widgets/camera_view/live_frame_source.h"
#include "widgets/camera_view/pattern_camera_pair.h"
#include "widgets/camera_view/stereo_camera_view.h"

using waymark::widgets::ImageOverlay;
using waymark::widgets::ImageView;
using waymark::widgets::LiveFrameSource;
using waymark::widgets::PatternCameraPair;
using waymark::widgets::StereoCameraView;

namespace {

double GreyStdDev(const QImage& image, const QRect& area) {
  double sum = 0.0;
  double sum2 = 0.0;
  int n = 0;
  for (int y = area.top(); y <= area.bottom(); y += 2) {
    for (int x = area.left(); x <= area.right(); x += 2) {
      const double g = qGray(image.pixel(x, y));
      sum += g;
      sum2 += g * g;
      ++n;
    }
  }
  const double mean = sum / n;
  return std::sqrt(std::max(0.0, sum2 / n - mean * mean));
}

// Pure overlay colours: the pattern is grey, so a saturated pixel comes from the overlay.
bool IsMagenta(QRgb c) { return qRed(c) > 180 && qBlue(c) > 180 && qGreen(c) < 90; }
bool IsCyan(QRgb c) { return qGreen(c) > 180 && qBlue(c) > 180 && qRed(c) < 90; }

int CountNear(const QImage& image, QPointF centre, int radius, bool (*test)(QRgb)) {
  int count = 0;
  for (int y = static_cast<int>(centre.y()) - radius; y <= centre.y() + radius; ++y) {
    for (int x = static_cast<int>(centre.x()) - radius; x <= centre.x() + radius; ++x) {
      if (x >= 0 && y >= 0 && x < image.width() && y < image.height() && test(image.pixel(x, y))) {
        ++count;
      }
    }
  }
  return count;
}

struct Rig {
  Rig()
      : pair(std::make_shared<PatternCameraPair>(waymark::gui_test::SmallPattern())), source(pair) {
    view.resize(1000, 480);
    view.setSource(&source);
    view.show();
  }
  std::shared_ptr<PatternCameraPair> pair;
  LiveFrameSource source;
  StereoCameraView view;
};

}  // namespace

class CameraViewTest : public QObject {
  Q_OBJECT

 private slots:
  void showsTheLivePair() {
    Rig rig;
    QVERIFY(QTest::qWaitForWindowExposed(&rig.view));
    QTRY_VERIFY_WITH_TIMEOUT(rig.view.framesShown() >= 5, 10000);
    QVERIFY(rig.source.isStreaming());
    const QImage shot = rig.view.grab().toImage();
    waymark::gui_test::SaveArtifact(shot, QStringLiteral("camera_view_pair.png"));
    for (const auto side : {StereoCameraView::Side::kLeft, StereoCameraView::Side::kRight}) {
      ImageView* image_view = rig.view.imageView(side);
      QCOMPARE(image_view->imageSize(), QSize(640, 512));
      const QRect area(image_view->mapTo(&rig.view, QPoint(0, 0)), image_view->size());
      const double spread = GreyStdDev(shot, area.adjusted(10, 10, -10, -10));
      qInfo("grey standard deviation on screen: %.1f", spread);
      QVERIFY2(spread > 15.0, qPrintable(QString::number(spread)));
    }
    QVERIFY2(rig.view.statusText().contains(QStringLiteral("640 × 512 px")),
             qPrintable(rig.view.statusText()));
    QVERIFY(rig.view.statusText().contains(QStringLiteral("fps")));
    QVERIFY(rig.view.displayedFps() > 0.0);
    // Hidden: the view lets go of the source, which stops grabbing.
    rig.view.hide();
    QVERIFY(!rig.source.isStreaming());
  }

  void showsTheSimulatedPair() {
    // The app's default source: the simulator's stereo pair of the demo cell (small here).
    waymark::sim::Scenario scenario = waymark::sim::DefaultScenario();
    waymark::sim::SetResolution(scenario, 320, 256);
    auto pair = std::make_shared<waymark::sim::SimulatedCameraPair>(scenario);
    LiveFrameSource source(pair);
    StereoCameraView view;
    view.resize(1000, 480);
    view.setSource(&source);
    view.show();
    QVERIFY(QTest::qWaitForWindowExposed(&view));
    QTRY_VERIFY_WITH_TIMEOUT(view.framesShown() >= 2, 30000);
    const QImage shot = view.grab().toImage();
    waymark::gui_test::SaveArtifact(shot, QStringLiteral("camera_view_simulated_pair.png"));
    for (const auto side : {StereoCameraView::Side::kLeft, StereoCameraView::Side::kRight}) {
      ImageView* image_view = view.imageView(side);
      QCOMPARE(image_view->imageSize(), QSize(320, 256));
      const QRect area(image_view->mapTo(&view, QPoint(0, 0)), image_view->size());
      const double spread = GreyStdDev(shot, area.adjusted(10, 10, -10, -10));
      qInfo("simulated pair, grey standard deviation on screen: %.1f", spread);
      QVERIFY2(spread > 10.0, qPrintable(QString::number(spread)));
    }
    view.hide();
  }

  void overlayIsDrawnWhereAsked() {
    Rig rig;
    QVERIFY(QTest::qWaitForWindowExposed(&rig.view));
    QTRY_VERIFY_WITH_TIMEOUT(rig.view.framesShown() >= 2, 10000);
    ImageOverlay overlay;
    overlay.crosses.push_back({QPointF(150.0, 120.0), 7, QColor(255, 0, 255), 9.0});
    waymark::widgets::OverlayEpipolarLine epipolar;  // v = 400
    epipolar.a = 0.0;
    epipolar.b = 1.0;
    epipolar.c = -400.0;
    epipolar.color = QColor(0, 255, 255);
    epipolar.width_px = 2.0;
    overlay.epipolar_lines.push_back(epipolar);
    overlay.polylines.push_back({{QPointF(400, 100), QPointF(500, 100), QPointF(500, 200)},
                                 true,
                                 QColor(0, 255, 255),
                                 2.0});
    overlay.points.push_back({QPointF(300.0, 300.0), QColor(255, 0, 255), 4.0});
    overlay.texts.push_back({QPointF(20.0, 480.0), QStringLiteral("overlay"), Qt::yellow});
    rig.view.setOverlay(StereoCameraView::Side::kRight, overlay);
    QTest::qWait(50);
    const QImage shot = rig.view.grab().toImage();
    waymark::gui_test::SaveArtifact(shot, QStringLiteral("camera_view_overlay.png"));
    ImageView* right = rig.view.imageView(StereoCameraView::Side::kRight);
    ImageView* left = rig.view.imageView(StereoCameraView::Side::kLeft);
    const auto on_screen = [&](ImageView* v, QPointF image_px) {
      return QPointF(v->mapTo(&rig.view, QPoint(0, 0))) + v->imageToWidget(image_px);
    };
    QVERIFY(CountNear(shot, on_screen(right, {150, 120}), 3, IsMagenta) >= 5);  // the cross
    QVERIFY(CountNear(shot, on_screen(right, {300, 300}), 2, IsMagenta) >= 5);  // the point
    QVERIFY(CountNear(shot, on_screen(right, {20, 400}), 2, IsCyan) >= 1);      // epipolar line
    QVERIFY(CountNear(shot, on_screen(right, {600, 400}), 2, IsCyan) >= 1);
    QVERIFY(CountNear(shot, on_screen(right, {450, 100}), 2, IsCyan) >= 1);  // polyline edge
    QVERIFY(CountNear(shot, on_screen(right, {450, 150}), 2, IsCyan) >= 1);  // closing edge
    // Nothing where nothing was asked, and nothing on the other image.
    QCOMPARE(CountNear(shot, on_screen(right, {150, 300}), 6, IsMagenta), 0);
    QCOMPARE(CountNear(shot, on_screen(right, {300, 200}), 6, IsCyan), 0);
    QCOMPARE(CountNear(shot, on_screen(left, {150, 120}), 6, IsMagenta), 0);
    QCOMPARE(CountNear(shot, on_screen(left, {20, 400}), 3, IsCyan), 0);
  }

  void greyValueUnderTheCursorIsTheCameras() {
    Rig rig;
    QVERIFY(QTest::qWaitForWindowExposed(&rig.view));
    QTRY_VERIFY_WITH_TIMEOUT(rig.view.framesShown() >= 2, 10000);
    rig.view.setSource(nullptr);  // freeze on the last pair
    const std::uint64_t shown = rig.view.lastPairId();
    // The same deterministic pattern, regenerated up to the pair on screen.
    PatternCameraPair reference(waymark::gui_test::SmallPattern());
    reference.Open();
    waymark::FramePair expected = reference.Grab();
    while (expected.pair_id < shown) expected = reference.Grab();

    ImageView* left = rig.view.imageView(StereoCameraView::Side::kLeft);
    QSignalSpy spy(left, &ImageView::cursorMoved);
    for (const QPoint pixel : {QPoint(37, 41), QPoint(333, 260), QPoint(600, 20)}) {
      const QPointF at = left->imageToWidget(QPointF(pixel));
      QMouseEvent move(QEvent::MouseMove, at, left->mapToGlobal(at), Qt::NoButton, Qt::NoButton,
                       Qt::NoModifier);
      QApplication::sendEvent(left, &move);
      QVERIFY(!spy.isEmpty());
      const QList<QVariant> args = spy.takeLast();
      const QPointF reported = args.at(0).toPointF();
      QVERIFY(std::abs(reported.x() - pixel.x()) < 0.51 &&
              std::abs(reported.y() - pixel.y()) < 0.51);
      QCOMPARE(args.at(1).toInt(), static_cast<int>(expected.left.at(pixel.x(), pixel.y())));
      QVERIFY2(rig.view.statusText().contains(QStringLiteral("grey %1").arg(args.at(1).toInt())),
               qPrintable(rig.view.statusText()));
    }
  }

  void wheelZoomKeepsThePixelAndShowsRawPixels() {
    Rig rig;
    QVERIFY(QTest::qWaitForWindowExposed(&rig.view));
    QTRY_VERIFY_WITH_TIMEOUT(rig.view.framesShown() >= 2, 10000);
    rig.view.setSource(nullptr);
    ImageView* left = rig.view.imageView(StereoCameraView::Side::kLeft);
    const QPointF anchor(left->width() * 0.4, left->height() * 0.6);
    const QPointF image_before = left->widgetToImage(anchor);
    const double zoom_before = left->zoom();
    for (int i = 0; i < 10; ++i) {
      QWheelEvent wheel(anchor, left->mapToGlobal(anchor), QPoint(), QPoint(0, 120), Qt::NoButton,
                        Qt::NoModifier, Qt::NoScrollPhase, false);
      QApplication::sendEvent(left, &wheel);
    }
    QVERIFY(left->zoom() > 8.0 * zoom_before);
    QVERIFY(!left->isFitted());
    const QPointF image_after = left->widgetToImage(anchor);
    QVERIFY((image_after - image_before).manhattanLength() < 1e-6);
    // Zoomed in, every screen pixel shows the raw image pixel it covers (nearest neighbour).
    const QImage shot = left->grab().toImage();
    int checked = 0;
    for (int y = 20; y < left->height() - 20; y += 37) {
      for (int x = 20; x < left->width() - 20; x += 41) {
        const QPointF p = left->widgetToImage(QPointF(x + 0.5, y + 0.5));
        const auto grey = left->greyValueAt(p);
        if (!grey) continue;
        // Stay away from pixel borders, where rounding can pick the neighbour.
        const double fx = p.x() + 0.5 - std::floor(p.x() + 0.5);
        const double fy = p.y() + 0.5 - std::floor(p.y() + 0.5);
        if (fx < 0.2 || fx > 0.8 || fy < 0.2 || fy > 0.8) continue;
        QVERIFY(std::abs(qGray(shot.pixel(x, y)) - *grey) <= 1);
        ++checked;
      }
    }
    QVERIFY(checked >= 20);
    // Double click fits again.
    QTest::mouseDClick(left, Qt::LeftButton, Qt::NoModifier, QPoint(10, 10));
    QVERIFY(left->isFitted());
  }
};

WAYMARK_GUI_TEST_MAIN(CameraViewTest)
#include "camera_view_test.moc"

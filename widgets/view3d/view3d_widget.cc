// SPDX-License-Identifier: GPL-3.0-or-later
#include "widgets/view3d/view3d_widget.h"

#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkCommand.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkGenericRenderWindowInteractor.h>
#include <vtkInteractorStyleTrackballCamera.h>
#include <vtkNew.h>
#include <vtkOpenGLFramebufferObject.h>
#include <vtkOpenGLState.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>

#include <QMouseEvent>
#include <QOpenGLContext>
#include <QOpenGLExtraFunctions>
#include <QOpenGLFunctions>
#include <QScreen>
#include <QSurfaceFormat>
#include <QWheelEvent>
#include <algorithm>
#include <chrono>
#include <cmath>

#include "widgets/view3d/cell_scene.h"

namespace waymark::widgets::view3d {
namespace {

// Software rasterisers (Mesa llvmpipe/softpipe, Xvfb) are slow with multisampled framebuffers and
// some of their versions resolve them wrongly: VTK renders single-sampled there.
bool IsSoftwareRenderer(const QString& renderer) {
  const QString r = renderer.toLower();
  return r.contains(QStringLiteral("llvmpipe")) || r.contains(QStringLiteral("softpipe")) ||
         r.contains(QStringLiteral("swrast"));
}

// How far below z = 0 the reset view still frames the scene (m).
constexpr double kTableContextDepthM = 0.15;

QSurfaceFormat VtkSurfaceFormat() {
  QSurfaceFormat format;
  format.setRenderableType(QSurfaceFormat::OpenGL);
  format.setVersion(3, 2);
  format.setProfile(QSurfaceFormat::CoreProfile);
  format.setSwapBehavior(QSurfaceFormat::DoubleBuffer);
  format.setRedBufferSize(8);
  format.setGreenBufferSize(8);
  format.setBlueBufferSize(8);
  format.setAlphaBufferSize(8);
  format.setDepthBufferSize(24);
  format.setStencilBufferSize(8);
  format.setSamples(0);  // VTK does its own multisampling in its framebuffer (when enabled)
  return format;
}

}  // namespace

void SetDefaultSurfaceFormat() { QSurfaceFormat::setDefaultFormat(VtkSurfaceFormat()); }

struct View3dWidget::Impl {
  vtkNew<vtkGenericOpenGLRenderWindow> window;
  vtkNew<vtkRenderer> renderer;
  vtkNew<vtkGenericRenderWindowInteractor> interactor;
  vtkNew<vtkInteractorStyleTrackballCamera> style;
  vtkNew<vtkCallbackCommand> window_callback;
  vtkNew<vtkCallbackCommand> render_request_callback;
  std::unique_ptr<CellScene> scene;
  bool graphics_ready = false;  // VTK's GL state lives in the current context
  bool render_pending = true;   // the next paintGL must re-render (not only blit)
  bool in_paint = false;
  bool multisampling = false;
  int render_count = 0;
  int context_initializations = 0;
  double last_render_ms = 0.0;
  QString gl_renderer;
};

View3dWidget::View3dWidget(QWidget* parent)
    : QOpenGLWidget(parent), impl_(std::make_unique<Impl>()) {
  setFormat(VtkSurfaceFormat());
  setUpdateBehavior(QOpenGLWidget::NoPartialUpdate);
  setFocusPolicy(Qt::StrongFocus);
  setMinimumSize(200, 150);
  Impl& d = *impl_;

  d.renderer->GradientBackgroundOn();
  d.renderer->SetBackground(0.13, 0.15, 0.19);
  d.renderer->SetBackground2(0.36, 0.40, 0.47);
  d.window->AddRenderer(d.renderer);
  // The host does the blit (paintGL); VTK must not render before the context exists.
  d.window->SetFrameBlitModeToNoBlit();
  d.window->SetReadyForRendering(false);
  d.window->SetMultiSamples(0);

  // The generic window asks its host to make the context current, to say whether it is, and
  // reports finished frames; renders outside paintGL (rare) only schedule a repaint.
  d.window_callback->SetClientData(this);
  d.window_callback->SetCallback(
      [](vtkObject*, unsigned long event_id, void* client_data, void* call_data) {
        auto* self = static_cast<View3dWidget*>(client_data);
        switch (event_id) {
          case vtkCommand::WindowMakeCurrentEvent: {
            // VTK calls MakeCurrent() in the middle of its own framebuffer work: only switch the
            // context, never QOpenGLWidget::makeCurrent(), which would also bind the widget's
            // framebuffer behind VTK's back (VTK then attaches its textures to Qt's framebuffer).
            QOpenGLContext* context = self->context();
            if (context != nullptr && QOpenGLContext::currentContext() != context) {
              context->makeCurrent(context->surface());
            }
            break;
          }
          case vtkCommand::WindowIsCurrentEvent: {
            const QOpenGLContext* current = QOpenGLContext::currentContext();
            *static_cast<bool*>(call_data) = current != nullptr && current == self->context();
            break;
          }
          case vtkCommand::WindowFrameEvent:
            if (!self->impl_->in_paint) self->update();
            break;
          default:
            break;
        }
      });
  d.window->AddObserver(vtkCommand::WindowMakeCurrentEvent, d.window_callback);
  d.window->AddObserver(vtkCommand::WindowIsCurrentEvent, d.window_callback);
  d.window->AddObserver(vtkCommand::WindowFrameEvent, d.window_callback);

  // The interaction style asks the interactor to render after each camera change; with
  // EnableRender off the interactor only fires RenderEvent, which becomes a batched request.
  d.interactor->EnableRenderOff();
  d.interactor->SetRenderWindow(d.window);
  d.interactor->SetInteractorStyle(d.style);
  d.render_request_callback->SetClientData(this);
  d.render_request_callback->SetCallback([](vtkObject*, unsigned long, void* client_data, void*) {
    static_cast<View3dWidget*>(client_data)->requestRender();
  });
  d.interactor->AddObserver(vtkCommand::RenderEvent, d.render_request_callback);
  d.interactor->Initialize();

  d.scene = std::make_unique<CellScene>(d.renderer, [this] { requestRender(); });
  resetView();
}

View3dWidget::~View3dWidget() {
  // The base class destroys the context after this destructor: release VTK's resources now, while
  // this object still exists, and stop listening to the context.
  if (context() != nullptr) {
    makeCurrent();
    releaseGraphics();
    disconnect(context(), nullptr, this, nullptr);
    doneCurrent();
  }
  impl_->window->RemoveAllObservers();
  impl_->interactor->RemoveAllObservers();
}

CellScene& View3dWidget::scene() { return *impl_->scene; }

void View3dWidget::requestRender() {
  impl_->render_pending = true;
  update();  // QWidget::update() coalesces: one paint per event-loop pass
}

void View3dWidget::resetView() {
  vtkCamera* camera = impl_->renderer->GetActiveCamera();
  camera->SetFocalPoint(0.0, 0.0, 0.0);
  camera->SetPosition(1.6, -2.2, 1.5);
  camera->SetViewUp(0.0, 0.0, 1.0);
  camera->SetViewAngle(30.0);
  // Frame what happens above the table top: the table's body below it is context, not content.
  double bounds[6];
  impl_->renderer->ComputeVisiblePropBounds(bounds);
  if (bounds[0] <= bounds[1]) {
    bounds[4] = std::max(bounds[4], std::min(bounds[5], -kTableContextDepthM));
    impl_->renderer->ResetCamera(bounds);
    // ResetCamera fits the bounding sphere, which leaves much empty space around a flat cell.
    camera->Dolly(1.3);
  } else {
    impl_->renderer->ResetCamera();
  }
  impl_->renderer->ResetCameraClippingRange();
  requestRender();
}

void View3dWidget::orbit(double azimuth_deg, double elevation_deg) {
  vtkCamera* camera = impl_->renderer->GetActiveCamera();
  camera->Azimuth(azimuth_deg);
  camera->Elevation(elevation_deg);
  camera->OrthogonalizeViewUp();
  impl_->renderer->ResetCameraClippingRange();
  requestRender();
}

View3dWidget::CameraState View3dWidget::cameraState() const {
  vtkCamera* camera = impl_->renderer->GetActiveCamera();
  CameraState state;
  camera->GetPosition(state.position.data());
  camera->GetFocalPoint(state.focal_point.data());
  camera->GetViewUp(state.view_up.data());
  return state;
}

void View3dWidget::setCameraState(const CameraState& state) {
  vtkCamera* camera = impl_->renderer->GetActiveCamera();
  camera->SetPosition(state.position.data());
  camera->SetFocalPoint(state.focal_point.data());
  camera->SetViewUp(state.view_up.data());
  impl_->renderer->ResetCameraClippingRange();
  requestRender();
}

std::optional<QPointF> View3dWidget::projectToWidget(const Eigen::Vector3d& p_in_world) const {
  vtkRenderer* renderer = impl_->renderer;
  vtkCamera* camera = renderer->GetActiveCamera();
  Eigen::Vector3d position;
  Eigen::Vector3d focal;
  camera->GetPosition(position.data());
  camera->GetFocalPoint(focal.data());
  if ((p_in_world - position).dot(focal - position) <= 0.0) return std::nullopt;
  renderer->SetWorldPoint(p_in_world.x(), p_in_world.y(), p_in_world.z(), 1.0);
  renderer->WorldToDisplay();
  double display[3];
  renderer->GetDisplayPoint(display);
  const int* size = impl_->window->GetSize();
  const double dpr = devicePixelRatioF();
  // VTK's display origin is the bottom-left corner, in device pixels.
  return QPointF(display[0] / dpr, (size[1] - display[1]) / dpr);
}

int View3dWidget::renderCount() const { return impl_->render_count; }
double View3dWidget::lastRenderMs() const { return impl_->last_render_ms; }
QString View3dWidget::glRenderer() const { return impl_->gl_renderer; }
bool View3dWidget::multisampling() const { return impl_->multisampling; }
int View3dWidget::contextInitializations() const { return impl_->context_initializations; }

void View3dWidget::initializeGL() {
  Impl& d = *impl_;
  // A QOpenGLWidget gets a new context when it moves to another top-level window; the old one
  // announces its end first, and VTK must drop everything it created in it.
  connect(
      context(), &QOpenGLContext::aboutToBeDestroyed, this,
      [this] {
        makeCurrent();
        releaseGraphics();
        doneCurrent();
      },
      Qt::DirectConnection);

  QOpenGLFunctions* f = context()->functions();
  d.gl_renderer = QString::fromLatin1(reinterpret_cast<const char*>(f->glGetString(GL_RENDERER)));
  d.multisampling = !IsSoftwareRenderer(d.gl_renderer);
  d.window->SetMultiSamples(d.multisampling ? 4 : 0);

  d.window->SetOwnContext(0);
  d.window->SetForceMaximumHardwareLineWidth(1);
  d.window->SetReadyForRendering(true);
  d.window->OpenGLInitContext();
  vtkOpenGLState* state = d.window->GetState();
  state->Reset();
  state->ResetFramebufferBindings();
  state->vtkglDepthFunc(GL_LEQUAL);  // Qt leaves GL_LESS; VTK expects GL_LEQUAL
  d.graphics_ready = true;
  d.render_pending = true;
  ++d.context_initializations;
  updateVtkSize();
}

void View3dWidget::releaseGraphics() {
  Impl& d = *impl_;
  if (!d.graphics_ready) return;
  d.window->Finalize();  // releases the renderers' and the window's GL resources
  d.window->SetReadyForRendering(false);
  d.graphics_ready = false;
  d.render_pending = true;
}

void View3dWidget::updateVtkSize() {
  const double dpr = devicePixelRatioF();
  const int device_width = std::max(1, static_cast<int>(std::lround(width() * dpr)));
  const int device_height = std::max(1, static_cast<int>(std::lround(height() * dpr)));
  Impl& d = *impl_;
  d.interactor->UpdateSize(device_width, device_height);  // also resizes the render window
  d.window->SetSize(device_width, device_height);
  d.window->SetDPI(static_cast<int>(std::lround(72.0 * dpr)));
  if (const QScreen* s = screen()) {
    d.window->SetScreenSize(static_cast<int>(s->size().width() * dpr),
                            static_cast<int>(s->size().height() * dpr));
  }
  d.render_pending = true;
}

void View3dWidget::resizeGL(int /*width*/, int /*height*/) { updateVtkSize(); }

void View3dWidget::paintGL() {
  Impl& d = *impl_;
  QOpenGLExtraFunctions* f = context()->extraFunctions();
  if (!d.graphics_ready) {
    f->glClearColor(0.13F, 0.15F, 0.19F, 1.0F);
    f->glClear(GL_COLOR_BUFFER_BIT);
    return;
  }
  vtkOpenGLState* state = d.window->GetState();
  state->Reset();  // Qt changed GL state behind VTK's cache, including the bound framebuffer
  state->ResetFramebufferBindings();
  state->Push();
  state->vtkglDepthFunc(GL_LEQUAL);
  if (d.render_pending) {
    d.in_paint = true;
    const auto start = std::chrono::steady_clock::now();
    d.window->Render();
    d.last_render_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    d.in_paint = false;
    d.render_pending = false;
    ++d.render_count;
  }
  // Rendering may have made another context current (e.g. progress updates of other widgets).
  makeCurrent();

  const double dpr = devicePixelRatioF();
  const int target_width = static_cast<int>(std::lround(width() * dpr));
  const int target_height = static_cast<int>(std::lround(height() * dpr));
  f->glBindFramebuffer(GL_DRAW_FRAMEBUFFER, defaultFramebufferObject());
  const GLenum draw_buffer = GL_COLOR_ATTACHMENT0;
  f->glDrawBuffers(1, &draw_buffer);
  const bool scissor = f->glIsEnabled(GL_SCISSOR_TEST) == GL_TRUE;
  if (scissor) {
    state->vtkglDisable(GL_SCISSOR_TEST);
    f->glDisable(GL_SCISSOR_TEST);
  }
  int* source_size = d.window->GetRenderFramebuffer()->GetLastSize();
  d.window->BlitDisplayFramebuffer(0, 0, 0, source_size[0], source_size[1], 0, 0, target_width,
                                   target_height, GL_COLOR_BUFFER_BIT, GL_LINEAR);
  // Opaque alpha, otherwise compositors (and Mesa) blend the view with what lies behind it.
  GLboolean color_mask[4];
  f->glGetBooleanv(GL_COLOR_WRITEMASK, color_mask);
  f->glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_TRUE);
  GLfloat clear_color[4];
  f->glGetFloatv(GL_COLOR_CLEAR_VALUE, clear_color);
  f->glClearColor(0.0F, 0.0F, 0.0F, 1.0F);
  f->glClear(GL_COLOR_BUFFER_BIT);
  f->glColorMask(color_mask[0], color_mask[1], color_mask[2], color_mask[3]);
  f->glClearColor(clear_color[0], clear_color[1], clear_color[2], clear_color[3]);
  if (scissor) {
    state->vtkglEnable(GL_SCISSOR_TEST);
    f->glEnable(GL_SCISSOR_TEST);
  }
  state->Pop();
  emit rendered(d.render_count);
}

namespace {

// Sets the interactor's event position (device pixels, VTK's bottom-left origin) and modifiers.
void SetEventInformation(vtkGenericRenderWindowInteractor* interactor, const QPointF& position,
                         Qt::KeyboardModifiers modifiers, double dpr, int repeat = 0) {
  interactor->SetEventInformationFlipY(static_cast<int>(std::lround(position.x() * dpr)),
                                       static_cast<int>(std::lround(position.y() * dpr)),
                                       (modifiers & Qt::ControlModifier) ? 1 : 0,
                                       (modifiers & Qt::ShiftModifier) ? 1 : 0, 0, repeat);
  interactor->SetAltKey((modifiers & Qt::AltModifier) ? 1 : 0);
}

}  // namespace

void View3dWidget::mousePressEvent(QMouseEvent* event) {
  auto* interactor = impl_->interactor.Get();
  SetEventInformation(interactor, event->position(), event->modifiers(), devicePixelRatioF(),
                      event->type() == QEvent::MouseButtonDblClick ? 1 : 0);
  switch (event->button()) {
    case Qt::LeftButton:
      interactor->InvokeEvent(vtkCommand::LeftButtonPressEvent, event);
      break;
    case Qt::MiddleButton:
      interactor->InvokeEvent(vtkCommand::MiddleButtonPressEvent, event);
      break;
    case Qt::RightButton:
      interactor->InvokeEvent(vtkCommand::RightButtonPressEvent, event);
      break;
    default:
      break;
  }
  event->accept();
}

void View3dWidget::mouseReleaseEvent(QMouseEvent* event) {
  auto* interactor = impl_->interactor.Get();
  SetEventInformation(interactor, event->position(), event->modifiers(), devicePixelRatioF());
  switch (event->button()) {
    case Qt::LeftButton:
      interactor->InvokeEvent(vtkCommand::LeftButtonReleaseEvent, event);
      break;
    case Qt::MiddleButton:
      interactor->InvokeEvent(vtkCommand::MiddleButtonReleaseEvent, event);
      break;
    case Qt::RightButton:
      interactor->InvokeEvent(vtkCommand::RightButtonReleaseEvent, event);
      break;
    default:
      break;
  }
  event->accept();
}

void View3dWidget::mouseMoveEvent(QMouseEvent* event) {
  auto* interactor = impl_->interactor.Get();
  SetEventInformation(interactor, event->position(), event->modifiers(), devicePixelRatioF());
  interactor->InvokeEvent(vtkCommand::MouseMoveEvent, event);
  event->accept();
}

void View3dWidget::wheelEvent(QWheelEvent* event) {
  auto* interactor = impl_->interactor.Get();
  SetEventInformation(interactor, event->position(), event->modifiers(), devicePixelRatioF());
  const int delta = event->angleDelta().y();
  if (delta > 0) {
    interactor->InvokeEvent(vtkCommand::MouseWheelForwardEvent, event);
  } else if (delta < 0) {
    interactor->InvokeEvent(vtkCommand::MouseWheelBackwardEvent, event);
  }
  event->accept();
}

void View3dWidget::enterEvent(QEnterEvent* event) {
  SetEventInformation(impl_->interactor, event->position(), event->modifiers(),
                      devicePixelRatioF());
  impl_->interactor->InvokeEvent(vtkCommand::EnterEvent, event);
  QOpenGLWidget::enterEvent(event);
}

void View3dWidget::leaveEvent(QEvent* event) {
  impl_->interactor->InvokeEvent(vtkCommand::LeaveEvent, event);
  QOpenGLWidget::leaveEvent(event);
}

}  // namespace waymark::widgets::view3d

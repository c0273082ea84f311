#include "render/viewer.h"

#include <epoxy/gl.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>

#include "render/gl_renderer.h"
#include "render/viewer_overlay.h"
#include "render/viewer_state.h"

namespace ptm {
namespace {

constexpr float kBackground[3] = {0.15f, 0.15f, 0.16f};  // Around the model, display values.
std::string g_glfw_error;  // The last message GLFW reported, for the GlError we throw.

void OnGlfwError(int code, const char* message) {
  g_glfw_error = std::to_string(code) + ": " + message;
}

// glfwInit, retried for a second when DISPLAY is set: an X server that has only just started
// (xvfb-run racing another xvfb-run on a shared machine) can refuse the first connections.
bool InitGlfw() {
  const char* display = std::getenv("DISPLAY");
  const int tries = display != nullptr && *display != '\0' ? 5 : 1;
  for (int i = 0; i < tries; ++i) {
    if (i > 0) std::this_thread::sleep_for(std::chrono::milliseconds(250));
    if (glfwInit()) return true;
  }
  return false;
}

// GLFW initialised and one window with a current GL 3.3 core context; undone on destruction.
class GlfwWindow {
 public:
  GlfwWindow(int width, int height, const std::string& title, bool visible) {
    glfwSetErrorCallback(OnGlfwError);
    if (!InitGlfw()) throw GlError("cannot initialise GLFW (is DISPLAY set?) " + g_glfw_error);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    glfwWindowHint(GLFW_VISIBLE, visible ? GLFW_TRUE : GLFW_FALSE);
    window_ = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
    if (window_ == nullptr) {
      glfwTerminate();
      throw GlError("cannot open a GL 3.3 core window: " + g_glfw_error);
    }
    glfwMakeContextCurrent(window_);
  }
  ~GlfwWindow() {
    glfwDestroyWindow(window_);
    glfwTerminate();
  }
  GlfwWindow(const GlfwWindow&) = delete;
  GlfwWindow& operator=(const GlfwWindow&) = delete;
  GLFWwindow* get() const { return window_; }

 private:
  GLFWwindow* window_ = nullptr;
};

// Everything the callbacks touch, reached through glfwGetWindowUserPointer.
struct Session {
  ViewerState state;
  bool dirty = true;            // Redraw on the next loop turn.
  bool dragging_light = false;  // Left button held (without shift).
  bool panning = false;         // Right or middle button, or shift + left, held.
  glm::dvec2 cursor{0, 0};      // Last cursor position, window coordinates.
};

Session& SessionOf(GLFWwindow* w) { return *static_cast<Session*>(glfwGetWindowUserPointer(w)); }

void OnMouseButton(GLFWwindow* w, int button, int action, int mods) {
  Session& s = SessionOf(w);
  const bool press = action == GLFW_PRESS;
  if (!press) {
    s.dragging_light = s.panning = false;
    return;
  }
  glfwGetCursorPos(w, &s.cursor.x, &s.cursor.y);
  if (button == GLFW_MOUSE_BUTTON_LEFT && !(mods & GLFW_MOD_SHIFT)) {
    s.dragging_light = true;
    s.state.SetLightFromCursor(s.cursor);
    s.dirty = true;
  } else {
    s.panning = true;
  }
}

void OnCursor(GLFWwindow* w, double x, double y) {
  Session& s = SessionOf(w);
  const glm::dvec2 p(x, y);
  if (s.dragging_light) s.state.SetLightFromCursor(p), s.dirty = true;
  if (s.panning) s.state.Pan(p - s.cursor), s.dirty = true;
  s.cursor = p;
}

void OnScroll(GLFWwindow* w, double, double dy) {
  Session& s = SessionOf(w);
  glfwGetCursorPos(w, &s.cursor.x, &s.cursor.y);
  s.state.ZoomAbout(s.cursor, std::pow(1.2, dy));
  s.dirty = true;
}

void OnKey(GLFWwindow* w, int key, int, int action, int) {
  if (action == GLFW_RELEASE) return;
  Session& s = SessionOf(w);
  ViewerState& v = s.state;
  constexpr double kStep = 0.05;  // Arrow keys: light (lu, lv) step.
  switch (key) {
    case GLFW_KEY_1:
      v.SetMode(RenderMode::kDefault);
      break;
    case GLFW_KEY_2:
      v.SetMode(RenderMode::kDiffuseGain);
      break;
    case GLFW_KEY_3:
      v.SetMode(RenderMode::kSpecular);
      break;
    case GLFW_KEY_4:
      v.SetMode(RenderMode::kNormals);
      break;
    case GLFW_KEY_M:
      v.CycleMode();
      break;
    case GLFW_KEY_EQUAL:
    case GLFW_KEY_KP_ADD:
      v.ScaleGain(1.1);
      break;
    case GLFW_KEY_MINUS:
    case GLFW_KEY_KP_SUBTRACT:
      v.ScaleGain(1 / 1.1);
      break;
    case GLFW_KEY_RIGHT_BRACKET:
      v.ScaleExponent(1.2);
      break;
    case GLFW_KEY_LEFT_BRACKET:
      v.ScaleExponent(1 / 1.2);
      break;
    case GLFW_KEY_LEFT:
      v.NudgeLight(-kStep, 0);
      break;
    case GLFW_KEY_RIGHT:
      v.NudgeLight(kStep, 0);
      break;
    case GLFW_KEY_UP:
      v.NudgeLight(0, kStep);
      break;
    case GLFW_KEY_DOWN:
      v.NudgeLight(0, -kStep);
      break;
    case GLFW_KEY_0:
    case GLFW_KEY_F:
      v.FitToWindow();
      break;
    case GLFW_KEY_R:
      v.SetLightFromCursor(v.window_size() * 0.5);
      break;
    case GLFW_KEY_ESCAPE:
    case GLFW_KEY_Q:
      glfwSetWindowShouldClose(w, GLFW_TRUE);
      break;
    default:
      return;
  }
  s.dirty = true;
}

void OnResize(GLFWwindow* w, int width, int height) {
  Session& s = SessionOf(w);
  s.state.SetWindowSize(width, height);
  s.dirty = true;
}

void InstallCallbacks(GLFWwindow* w, Session* session) {
  glfwSetWindowUserPointer(w, session);
  glfwSetMouseButtonCallback(w, OnMouseButton);
  glfwSetCursorPosCallback(w, OnCursor);
  glfwSetScrollCallback(w, OnScroll);
  glfwSetKeyCallback(w, OnKey);
  glfwSetWindowSizeCallback(w, OnResize);
}

// The whole window: background, the model where the state puts it, the overlay.
void DrawFrame(GLFWwindow* window, const ViewerState& state, bool linear_light,
               GlRenderer* renderer, LightOverlay* overlay) {
  int width = 0, height = 0;
  glfwGetFramebufferSize(window, &width, &height);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glViewport(0, 0, width, height);
  glClearColor(kBackground[0], kBackground[1], kBackground[2], 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  // The window is 8-bit display values: encode linear-light models as `ptm render` does.
  renderer->Draw(state.render(), state.Placement(), linear_light);
  if (overlay) overlay->Draw(width, height, state.render().light_in_object);
}

}  // namespace

std::string ViewerControls() {
  return "  left drag            move the light over the hemisphere (arrow keys: nudge it)\n"
         "  wheel                zoom about the cursor\n"
         "  right drag, shift+left drag   pan\n"
         "  1 2 3 4, m           mode: default, diffuse-gain, specular, normals; m cycles\n"
         "  + -                  diffuse gain up, down\n"
         "  ] [                  specular exponent up, down\n"
         "  0 or f               fit the model to the window;  r: light from overhead\n"
         "  q or Esc             quit\n";
}

void RunViewer(const Model& model, const ViewerOptions& options) {
  const double shrink = std::min({1.0, static_cast<double>(options.max_window_width) / model.width,
                                  static_cast<double>(options.max_window_height) / model.height});
  const int width = std::max(64, static_cast<int>(model.width * shrink));
  const int height = std::max(64, static_cast<int>(model.height * shrink));
  GlfwWindow window(width, height, options.title, true);
  GlRenderer renderer(model);
  std::unique_ptr<LightOverlay> overlay;
  if (options.overlay) overlay = std::make_unique<LightOverlay>();
  if (options.verbose)
    std::fprintf(stderr, "view: %s\n%s", renderer.Describe().c_str(), ViewerControls().c_str());
  Session session{ViewerState(model.width, model.height, options.render)};
  int w = 0, h = 0;
  glfwGetWindowSize(window.get(), &w, &h);
  session.state.SetWindowSize(w, h);
  session.state.FitToWindow();
  InstallCallbacks(window.get(), &session);
  glfwSwapInterval(1);
  while (!glfwWindowShouldClose(window.get())) {
    if (session.dirty) {
      DrawFrame(window.get(), session.state, model.linear_light, &renderer, overlay.get());
      glfwSwapBuffers(window.get());
      glfwSetWindowTitle(window.get(), session.state.Title(options.title).c_str());
      session.dirty = false;
    }
    glfwWaitEvents();  // Nothing changes between events: draw only when something did.
  }
}

cv::Mat ViewerScreenshot(const Model& model, const RenderOptions& render) {
  GlfwWindow window(64, 64, "ptm view (screenshot)", false);
  cv::Mat out;
  GlRenderer renderer(model);  // Destroyed before the window, while its context is current.
  renderer.Render(render, &out);
  return out;
}

cv::Mat ViewerWindowFrame(const Model& model, const ViewerState& state, bool overlay,
                          bool after_offscreen_pass) {
  const int width = static_cast<int>(state.window_size().x),
            height = static_cast<int>(state.window_size().y);
  GlfwWindow window(width, height, "ptm view (frame)", false);
  GlRenderer renderer(model);
  std::unique_ptr<LightOverlay> widget;
  if (overlay) widget = std::make_unique<LightOverlay>();
  if (after_offscreen_pass) renderer.RenderOffscreen(state.render());
  DrawFrame(window.get(), state, model.linear_light, &renderer, widget.get());
  int fb_width = 0, fb_height = 0;
  glfwGetFramebufferSize(window.get(), &fb_width, &fb_height);
  cv::Mat frame(fb_height, fb_width, CV_8UC3);
  glReadBuffer(GL_BACK);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, fb_width, fb_height, GL_RGB, GL_UNSIGNED_BYTE, frame.data);
  glFinish();
  cv::flip(frame, frame, 0);  // The window's framebuffer rows run bottom to top.
  return frame;
}

std::vector<double> ViewerFrameSeconds(const Model& model, const ViewerState& state, int frames) {
  GlfwWindow window(static_cast<int>(state.window_size().x), static_cast<int>(state.window_size().y),
                    "ptm view (frame rate)", false);
  GlRenderer renderer(model);
  LightOverlay widget;
  ViewerState moving = state;
  std::vector<double> seconds;
  for (int i = -1; i < frames; ++i) {
    // As a drag does: the light under a cursor circling the window's centre.
    const double a = 0.25 * (i + 1), r = 0.3 * std::min(state.window_size().x, state.window_size().y);
    moving.SetLightFromCursor(0.5 * state.window_size() + r * glm::dvec2(std::cos(a), std::sin(a)));
    const auto start = std::chrono::steady_clock::now();
    DrawFrame(window.get(), moving, model.linear_light, &renderer, &widget);
    glfwSwapBuffers(window.get());
    glFinish();
    if (i >= 0)
      seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  return seconds;
}

}  // namespace ptm

#include "texel/io/json_write.h"
#include "texel/view/viewer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <optional>

#include <epoxy/gl.h>
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>

#include "texel/core/error.h"
#include "texel/core/interrupt.h"
#include "texel/io/dataset.h"
#include "texel/core/log.h"
#include "texel/gpu/gl_objects.h"
#include "texel/gpu/window.h"
#include "texel/io/atomic_file.h"
#include "texel/io/image_io.h"
#include "texel/render/view_select.h"
#include "texel/view/orbit_camera.h"
#include "texel/view/sensor_overlay.h"
#include "texel/view/view_script.h"

namespace texel::view {

namespace {

using Clock = std::chrono::steady_clock;

// An offscreen colour target the scene is drawn into, then blitted (scaled) to the window.
struct SceneTarget {
  gpu::Framebuffer fbo;
  gpu::Texture color;
  int w = 0, h = 0;
  void ensure(int width, int height) {
    if (width == w && height == h && fbo) return;
    w = width;
    h = height;
    color = gpu::make_texture(GL_TEXTURE_2D);
    glTextureStorage2D(color.id(), 1, GL_RGBA8, w, h);
    fbo = gpu::make_framebuffer();
    glNamedFramebufferTexture(fbo.id(), GL_COLOR_ATTACHMENT0, color.id(), 0);
  }
};

struct ViewerState {
  const TexelModel& model;
  ViewerOptions opts;
  render::RenderOptions ro;
  OrbitCamera camera;
  double vfov = 1.0;
  std::vector<char> visible;
  bool show_sensors = false, fly_mode = false, hide_ui = false;
  bool dirty = true;
  Clock::time_point last_motion = Clock::now() - std::chrono::seconds(10);
  std::vector<Mat4d> history;  // views to go back to
  double last_x = 0, last_y = 0;
  std::string screenshot_request;
  std::string status;
  std::vector<double> frame_ms;     // render time of each rendered frame (glFinish'ed)
  std::vector<double> interval_ms;  // whole loop iteration of each rendered frame: input, render, blit,
                                    // panel, swap; what the user sees as the frame rate
  std::vector<double> scale;        // resolution scale of each rendered frame (1 when still)
  std::vector<int> scans;           // scans drawn in each rendered frame
  // At a jump to a scan or test view, that view's own intrinsics (principal point included), so
  // the window shows exactly what `texel render --view` does; any camera motion drops them.
  std::optional<CameraView> exact_view;

  explicit ViewerState(const TexelModel& m, const ViewerOptions& o)
      : model(m), opts(o), ro(o.render), camera(estimate_up(m)), visible(m.scans.size(), 1), hide_ui(o.hide_ui) {
    // --exclude-scan: those scans start hidden (the panel's check boxes can bring them back).
    for (int k : o.render.exclude_scans) visible.at(static_cast<size_t>(k)) = 0;
  }

  void moved() {
    exact_view.reset();
    dirty = true;
    last_motion = Clock::now();
  }
  bool moving() const { return Clock::now() - last_motion < std::chrono::milliseconds(250); }

  double scene_radius() const { return std::max(0.5 * model.bounds.size().norm(), 1e-3); }

  void go_to(const CameraView& v) {
    history.push_back(camera.world_from_camera());
    vfov = 2 * std::atan(v.intrinsics.h / (2 * v.intrinsics.fy));
    const Vec3d eye = v.world_from_camera.block<3, 1>(0, 3);
    const double d = model.bounds.empty() ? 1.0 : std::max((model.bounds.center() - eye).norm(), 1e-3);
    camera.set_pose(v.world_from_camera, d);
    exact_view = v;
    dirty = true;
  }
  // "scan:K", "test:K", "home"; throws texel::Error on a bad spec, its message starting with
  // `who` (the option or the script action that gave it).
  void go_to(const std::string& spec, const std::string& who = "--view") {
    auto index = [&](size_t prefix, size_t n) {
      const auto i = render::parse_view_index(spec.substr(prefix));
      const long k = i ? static_cast<long>(*i) : -1;
      if (k < 0 || static_cast<size_t>(k) >= n)
        throw Error(fmt::format("{} {}: index out of range (0..{})", who, spec, n == 0 ? 0 : n - 1));
      return static_cast<size_t>(k);
    };
    if (spec == "home") {
      home();
    } else if (spec.rfind("scan:", 0) == 0) {
      go_to(model.scan_view(index(5, model.scans.size())));
    } else if (spec.rfind("test:", 0) == 0) {
      if (model.test_views.empty()) throw Error(who + " " + spec + ": the dataset has no test views");
      go_to(model.test_views[index(5, model.test_views.size())]);
    } else {
      throw Error(who + " " + spec + ": expected scan:K, test:K or home");
    }
  }
  void home() {
    go_to(model.scan_view(0));
    camera.frame(model.bounds, vfov);
    exact_view.reset();
  }
  void back() {
    if (history.empty()) return;
    camera.set_pose(history.back(), camera.pivot_distance());
    history.pop_back();
    exact_view.reset();
    dirty = true;
  }

  CameraView current_view(int w, int h) const {
    if (exact_view) return render::resize_view(*exact_view, w, h);
    CameraView v;
    v.name = "viewer";
    const double f = h / (2 * std::tan(vfov / 2));
    v.intrinsics.fx = v.intrinsics.fy = f;
    v.intrinsics.cx = w / 2.0;
    v.intrinsics.cy = h / 2.0;
    v.intrinsics.w = w;
    v.intrinsics.h = h;
    v.world_from_camera = camera.world_from_camera();
    return v;
  }

  // fast: a moving frame, at most moving_max_scans scans (0 = all).
  render::RenderOptions effective_options(bool fast, int moving_max_scans = 0) const {
    render::RenderOptions r = ro;
    r.exclude_scans.clear();
    for (size_t i = 0; i < visible.size(); ++i)
      if (!visible[i]) r.exclude_scans.push_back(static_cast<int>(i));
    if (fast) {
      // Moving: one sample, and level of detail at about two pixels a cell even when it is off.
      r.samples = 1;
      r.lod = true;
      r.lod_pixels = std::max(r.lod_pixels, 2.0);
      if (moving_max_scans > 0 && (r.max_scans == 0 || moving_max_scans < r.max_scans)) r.max_scans = moving_max_scans;
    }
    return r;
  }
};

void run_action(ViewerState& st, const ScriptAction& a) {
  const auto& v = a.value;
  if (a.verb == "mode") {
    auto m = render::parse_mode(v.get<std::string>());
    if (!m) throw Error("script: unknown mode " + v.get<std::string>());
    st.ro.mode = *m;
  } else if (a.verb == "compositor") {
    auto c = render::parse_compositor(v.get<std::string>());
    if (!c) throw Error("script: unknown compositor " + v.get<std::string>());
    st.ro.compositor = *c;
  } else if (a.verb == "orbit") {
    st.camera.orbit(v[0].get<double>(), v[1].get<double>());
    st.moved();
  } else if (a.verb == "pan") {
    st.camera.pan(v[0].get<double>(), v[1].get<double>());
    st.moved();
  } else if (a.verb == "zoom") {
    st.camera.zoom(v.get<double>());
    st.moved();
  } else if (a.verb == "fly") {
    st.camera.fly(Vec3d(v[0].get<double>(), v[1].get<double>(), v[2].get<double>()));
    st.moved();
  } else if (a.verb == "view") {
    st.go_to(v.get<std::string>());
  } else if (a.verb == "screenshot") {
    st.screenshot_request = v.get<std::string>();
  } else if (a.verb == "hide_ui") {
    st.hide_ui = v.get<bool>();
  } else if (a.verb == "option") {
    for (auto it = v.begin(); it != v.end(); ++it) apply_option(st.ro, it.key(), it.value().get<double>());
  }
  st.dirty = true;
}

ImageU8 read_back_buffer(int w, int h) {
  ImageU8 img(w, h, 3);
  std::vector<uint8_t> rows(static_cast<size_t>(w) * h * 3);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, w, h, GL_RGB, GL_UNSIGNED_BYTE, rows.data());
  for (int y = 0; y < h; ++y)
    std::memcpy(img.row(y), rows.data() + static_cast<size_t>(h - 1 - y) * w * 3, static_cast<size_t>(w) * 3);
  return img;
}

// render_ms: the renderer's part; frame_ms: the whole previous frame (panel and swap included).
void draw_panel(ViewerState& st, double render_ms, double frame_ms, const render::FrameStats& frame,
                const MovingBudget& budget) {
  ImGui::SetNextWindowPos(ImVec2(8, 8), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(330, 0), ImGuiCond_FirstUseEver);
  ImGui::Begin("texel");
  ImGui::Text("%.1f FPS  frame %.1f ms, render %.1f ms", frame_ms > 0 ? 1000.0 / frame_ms : 0.0, frame_ms,
              render_ms);
  if (st.moving()) {
    if (budget.max_scans() > 0)
      ImGui::Text("moving: %.0f %% resolution, %d scans at most", 100 * budget.scale(), budget.max_scans());
    else
      ImGui::Text("moving: %.0f %% resolution", 100 * budget.scale());
  }
  ImGui::Text("%.2f M triangles, %d scans drawn, %d culled", frame.triangles / 1e6, frame.scans_drawn,
              frame.scans_culled);
  static const render::Mode modes[] = {render::Mode::Default, render::Mode::ScanId, render::Mode::Reliability,
                                       render::Mode::Best, render::Mode::Blend, render::Mode::Xray};
  if (ImGui::BeginCombo("mode", render::to_string(st.ro.mode))) {
    for (auto m : modes)
      if (ImGui::Selectable(render::to_string(m), m == st.ro.mode)) {
        st.ro.mode = m;
        st.dirty = true;
      }
    ImGui::EndCombo();
  }
  static const render::Compositor comps[] = {render::Compositor::Auto, render::Compositor::Projective,
                                             render::Compositor::Passes};
  if (ImGui::BeginCombo("compositor", render::to_string(st.ro.compositor))) {
    for (auto c : comps)
      if (ImGui::Selectable(render::to_string(c), c == st.ro.compositor)) {
        st.ro.compositor = c;
        st.dirty = true;
      }
    ImGui::EndCombo();
  }
  if (st.ro.mode == render::Mode::Reliability) {
    static const render::ReliabilityTerm terms[] = {render::ReliabilityTerm::W, render::ReliabilityTerm::Normal,
                                                    render::ReliabilityTerm::Pov, render::ReliabilityTerm::Range,
                                                    render::ReliabilityTerm::Triangle};
    if (ImGui::BeginCombo("term", render::to_string(st.ro.reliability_term))) {
      for (auto t : terms)
        if (ImGui::Selectable(render::to_string(t), t == st.ro.reliability_term)) {
          st.ro.reliability_term = t;
          st.dirty = true;
        }
      ImGui::EndCombo();
    }
  }
  if (ImGui::CollapsingHeader("reliability", ImGuiTreeNodeFlags_DefaultOpen)) {
    auto term = [&](const char* name, double& e, double def) {
      bool on = e != 0;
      ImGui::PushID(name);
      if (ImGui::Checkbox("##on", &on)) {
        e = on ? def : 0;
        st.dirty = true;
      }
      ImGui::SameLine();
      float f = static_cast<float>(e);
      if (ImGui::SliderFloat(name, &f, 0.0f, 16.0f, "%.2f")) {
        e = f;
        st.dirty = true;
      }
      ImGui::PopID();
    };
    auto& p = st.ro.reliability;
    term("alpha (normal)", p.alpha, 1);
    term("beta (view)", p.beta, 8);
    term("gamma (range)", p.gamma, 1);
    term("delta (triangle)", p.delta, 1);
    float kt = static_cast<float>(p.k_tau), ct = static_cast<float>(p.c_tau);
    if (ImGui::SliderFloat("k_tau", &kt, 0.0f, 10.0f)) { p.k_tau = kt; st.dirty = true; }
    if (ImGui::SliderFloat("c_tau", &ct, 0.0f, 10.0f)) { p.c_tau = ct; st.dirty = true; }
    // Supersampling takes a square count (1, 4, 9, 16), as --samples does.
    int per_axis = std::clamp(render::samples_per_axis(st.ro.samples), 1, 4) - 1;
    if (ImGui::Combo("samples", &per_axis, "1\0" "4\0" "9\0" "16\0")) {
      st.ro.samples = (per_axis + 1) * (per_axis + 1);
      st.dirty = true;
    }
    if (ImGui::Checkbox("level of detail", &st.ro.lod)) st.dirty = true;
    float lp = static_cast<float>(st.ro.lod_pixels);
    if (ImGui::SliderFloat("LOD pixels", &lp, 0.5f, 8.0f)) { st.ro.lod_pixels = lp; st.dirty = true; }
    if (ImGui::SliderInt("max scans (0 = all)", &st.ro.max_scans, 0, static_cast<int>(st.model.scans.size())))
      st.dirty = true;
  }
  if (ImGui::CollapsingHeader("scans")) {
    for (size_t i = 0; i < st.model.scans.size(); ++i) {
      ImGui::PushID(static_cast<int>(i));
      bool vis = st.visible[i];
      if (ImGui::Checkbox("##vis", &vis)) {
        st.visible[i] = vis;
        st.dirty = true;
      }
      ImGui::SameLine();
      if (ImGui::SmallButton(fmt::format("{} {}", i, st.model.scans[i].name).c_str())) st.go_to(st.model.scan_view(i));
      ImGui::PopID();
    }
    if (ImGui::Checkbox("sensor positions and frusta", &st.show_sensors)) st.dirty = true;
  }
  if (!st.model.test_views.empty() && ImGui::CollapsingHeader("test views")) {
    for (size_t i = 0; i < st.model.test_views.size(); ++i)
      if (ImGui::SmallButton(fmt::format("test {} {}", i, st.model.test_views[i].name).c_str()))
        st.go_to(st.model.test_views[i]);
  }
  float bg[3] = {st.ro.background.x(), st.ro.background.y(), st.ro.background.z()};
  if (ImGui::ColorEdit3("background", bg)) {
    st.ro.background = Eigen::Vector3f(bg[0], bg[1], bg[2]);
    st.dirty = true;
  }
  if (ImGui::Button("frame all (R)")) st.home();
  ImGui::SameLine();
  if (ImGui::Button("back (Bksp)")) st.back();
  ImGui::SameLine();
  if (ImGui::Button("screenshot (P)")) st.screenshot_request = "texel-screenshot.png";
  ImGui::TextDisabled("drag: orbit  right/middle: pan  wheel: zoom");
  ImGui::TextDisabled("F: fly (WASD/QE, drag looks)  1-9: scans  H: hide");
  if (!st.status.empty()) ImGui::TextWrapped("%s", st.status.c_str());
  ImGui::End();
}

void handle_input(ViewerState& st, GLFWwindow* win, double dt) {
  ImGuiIO& io = ImGui::GetIO();
  double x, y;
  glfwGetCursorPos(win, &x, &y);
  const double dx = x - st.last_x, dy = y - st.last_y;
  st.last_x = x;
  st.last_y = y;
  if (!io.WantCaptureMouse && (dx != 0 || dy != 0)) {
    int w, h;
    glfwGetWindowSize(win, &w, &h);
    const double rad = 2.5 / std::max(h, 1);
    if (glfwGetMouseButton(win, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS) {
      if (st.fly_mode) st.camera.look(dx * rad, dy * rad);
      else st.camera.orbit(dx * rad, dy * rad);
      st.moved();
    } else if (glfwGetMouseButton(win, GLFW_MOUSE_BUTTON_RIGHT) == GLFW_PRESS ||
               glfwGetMouseButton(win, GLFW_MOUSE_BUTTON_MIDDLE) == GLFW_PRESS) {
      st.camera.pan(dx / std::max(h, 1), dy / std::max(h, 1));
      st.moved();
    }
  }
  if (!io.WantCaptureKeyboard) {
    Vec3d move = Vec3d::Zero();
    auto key = [&](int k) { return glfwGetKey(win, k) == GLFW_PRESS; };
    if (key(GLFW_KEY_W)) move.z() -= 1;
    if (key(GLFW_KEY_S)) move.z() += 1;
    if (key(GLFW_KEY_A)) move.x() -= 1;
    if (key(GLFW_KEY_D)) move.x() += 1;
    if (key(GLFW_KEY_E)) move.y() += 1;
    if (key(GLFW_KEY_Q)) move.y() -= 1;
    if (!move.isZero()) {
      st.camera.fly(move * st.scene_radius() * 0.5 * dt);
      st.moved();
    }
  }
}

void on_scroll(GLFWwindow* win, double, double yoff) {
  auto* st = static_cast<ViewerState*>(glfwGetWindowUserPointer(win));
  if (ImGui::GetIO().WantCaptureMouse) return;
  st->camera.zoom(yoff);
  st->moved();
}

void on_key(GLFWwindow* win, int key, int, int action, int mods) {
  auto* st = static_cast<ViewerState*>(glfwGetWindowUserPointer(win));
  if (action != GLFW_PRESS || ImGui::GetIO().WantCaptureKeyboard) return;
  (void)mods;
  if (key == GLFW_KEY_ESCAPE) glfwSetWindowShouldClose(win, 1);
  else if (key == GLFW_KEY_R || key == GLFW_KEY_HOME) st->home();
  else if (key == GLFW_KEY_BACKSPACE) st->back();
  else if (key == GLFW_KEY_F) st->fly_mode = !st->fly_mode;
  else if (key == GLFW_KEY_H) { st->hide_ui = !st->hide_ui; st->dirty = true; }
  else if (key == GLFW_KEY_P || key == GLFW_KEY_F12) st->screenshot_request = "texel-screenshot.png";
  else if (key == GLFW_KEY_T && !st->model.test_views.empty()) {
    static size_t next = 0;
    st->go_to(st->model.test_views[next++ % st->model.test_views.size()]);
  } else if (key >= GLFW_KEY_1 && key <= GLFW_KEY_9) {
    const size_t k = static_cast<size_t>(key - GLFW_KEY_1);
    if (k < st->model.scans.size()) st->go_to(st->model.scan_view(k));
  }
}

}  // namespace

int run_viewer(const TexelModel& model, const ViewerOptions& opts) {
  render::check_options(opts.render);
  render::check_exclusions(model, opts.render.exclude_scans);
  std::vector<ScriptAction> script;
  if (!opts.script.empty()) {
    script = load_script(opts.script);
    check_schedule(script, opts.script, opts.frames);
  }
  const bool script_quits = std::any_of(script.begin(), script.end(), quits);
  // --screenshot with a script that neither quits nor is bounded by --frames: the run ends once
  // the script has run out and the camera is still (at the third frame at the earliest, as
  // without a script), and the screenshot shows that.
  const bool end_with_script = !opts.screenshot.empty() && opts.frames == 0 && !script_quits;

  ViewerState st(model, opts);
  // Bad --view specs, and a script's views this model lacks, fail before a window opens.
  // (The camera these moves leave is reset below, and the history cleared.)
  std::vector<std::filesystem::path> shots;
  for (size_t i = 0; i < script.size(); ++i) {
    if (script[i].verb == "view")
      st.go_to(script[i].value.get<std::string>(), fmt::format("{}: action {}: view", opts.script.string(), i));
    if (script[i].verb == "screenshot") {
      shots.emplace_back(script[i].value.get<std::string>());
      if (!opts.stats.empty() && same_output(shots.back(), opts.stats))
        fail(opts.stats, fmt::format("--stats and {}'s screenshot action {} name the same file", opts.script.string(), i));
    }
  }
  check_outputs_not_input(model, shots, opts.script.string() + ": a screenshot action");
  if (!opts.initial_view.empty()) st.go_to(opts.initial_view);
  gpu::WindowContext ctx(opts.width, opts.height, "texel view - " + model.root.filename().string());
  GLFWwindow* win = ctx.window();
  render::Renderer renderer(ctx, model);
  glfwSetWindowUserPointer(win, &st);
  glfwSetScrollCallback(win, on_scroll);
  glfwSetKeyCallback(win, on_key);

  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini next to the user's files
  ImGui_ImplGlfw_InitForOpenGL(win, true);
  ImGui_ImplOpenGL3_Init("#version 450 core");
  // Shut down however the loop ends (an interrupt or a failed screenshot unwinds through here).
  struct ImGuiShutdown {
    ~ImGuiShutdown() {
      ImGui_ImplOpenGL3_Shutdown();
      ImGui_ImplGlfw_Shutdown();
      ImGui::DestroyContext();
    }
  } imgui_shutdown;

  if (!opts.initial_view.empty()) st.go_to(opts.initial_view);
  else st.home();
  st.history.clear();

  SensorOverlay overlay(model);
  SceneTarget full, fast;
  size_t next_action = 0;
  const auto start = Clock::now();
  int frame = 0;
  auto prev = Clock::now();
  double shown_ms = 0, shown_interval_ms = 0;
  MovingBudget budget(opts.moving_scale, opts.moving_target_ms);
  std::string failure;
  bool quit = false, last = false;

  while (!glfwWindowShouldClose(win) && !last) {
    glfwPollEvents();
    throw_if_interrupted();  // SIGINT / SIGTERM end the run now, before anything more is written
    const auto now = Clock::now();
    const double dt = std::chrono::duration<double>(now - prev).count();
    prev = now;
    const double t = std::chrono::duration<double>(now - start).count();
    // Scripted actions due at this frame / time (a screenshot after a move is taken at full quality).
    while (next_action < script.size()) {
      const ScriptAction& a = script[next_action];
      const bool due = a.frame ? frame >= *a.frame : t >= *a.time;
      if (!due) break;
      if (a.verb == "quit") quit = quit || quits(a);
      else run_action(st, a);
      ++next_action;
    }
    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    handle_input(st, win, dt);

    int w, h;
    ctx.framebuffer_size(w, h);
    if (w <= 0 || h <= 0) {
      ImGui::EndFrame();
      glfwWaitEventsTimeout(0.1);
      continue;
    }
    // The run's last frame: the script's quit or the last of --frames; drawn at full quality.
    last = quit || (opts.frames > 0 && frame + 1 >= opts.frames) ||
           (end_with_script && next_action >= script.size() && frame + 1 >= 3 && !st.moving());
    // While the camera moves: reduced resolution and 1 sample; full quality when it stops and for screenshots.
    const bool fast_path = st.moving() && !last && st.screenshot_request.empty();
    const auto frame_start = Clock::now();
    SceneTarget& target = fast_path ? fast : full;
    const int tw = fast_path ? std::max(1, static_cast<int>(w * budget.scale())) : w;
    const int th = fast_path ? std::max(1, static_cast<int>(h * budget.scale())) : h;
    bool rendered = false;
    if (st.dirty || fast_path || target.w != tw || target.h != th) {
      target.ensure(tw, th);
      const CameraView view = st.current_view(tw, th);
      renderer.draw(view, st.effective_options(fast_path, budget.max_scans()), target.fbo.id());
      if (st.show_sensors) overlay.draw(view, target.fbo.id());
      rendered = true;
      if (!fast_path) st.dirty = false;
    }
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
    glViewport(0, 0, w, h);
    glBlitNamedFramebuffer(target.fbo.id(), 0, 0, 0, tw, th, 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_LINEAR);
    if (rendered) {
      glFinish();
      const double ms = std::chrono::duration<double, std::milli>(Clock::now() - frame_start).count();
      st.frame_ms.push_back(ms);
      shown_ms = ms;
    }
    if (!st.hide_ui) {
      draw_panel(st, shown_ms, shown_interval_ms, renderer.last_frame(), budget);
      ImGui::Render();
      ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
    } else {
      ImGui::EndFrame();
    }
    // A script's screenshot due at the last frame and the --screenshot are both taken.
    std::vector<std::pair<std::string, bool>> saves;  // file, whether a failure ends the run
    if (!st.screenshot_request.empty()) saves.emplace_back(st.screenshot_request, !script.empty());
    if (last && !opts.screenshot.empty()) saves.emplace_back(opts.screenshot.string(), true);
    st.screenshot_request.clear();
    if (!saves.empty()) {
      const ImageU8 shot = read_back_buffer(w, h);
      for (const auto& [file, fatal] : saves) {
        try {
          write_file_atomic(file, encode_color_for(file, shot));  // PNG, JPEG, ... by name
          st.status = "saved " + file;
          spdlog::info("screenshot {}", file);
        } catch (const Interrupted&) {
          throw;
        } catch (const Error& e) {
          st.status = e.what();
          if (fatal && failure.empty()) {
            failure = e.what();  // reported once the window is closed, as any command's error
            last = true;
          }
        }
      }
    }
    glfwSwapBuffers(win);
    if (rendered) {
      // The whole frame as the user sees it, swap included (glFinish: under Xvfb or a compositor the
      // swap may otherwise return before the copy is done).
      glFinish();
      const double ms = std::chrono::duration<double, std::milli>(Clock::now() - now).count();
      st.interval_ms.push_back(ms);
      st.scale.push_back(fast_path ? static_cast<double>(tw) / w : 1.0);
      st.scans.push_back(renderer.last_frame().scans_drawn);
      shown_interval_ms = ms;
      if (fast_path) budget.update(ms, renderer.last_frame().scans_drawn);
    }
    ++frame;
    // Nothing to draw and nothing scripted by frame: wait for input (or the next timed action)
    // instead of spinning; the timeout keeps interrupts and timed actions prompt.
    if (!last && opts.frames == 0 && !st.dirty && !st.moving()) {
      if (next_action >= script.size()) {
        glfwWaitEventsTimeout(0.05);
      } else if (const ScriptAction& a = script[next_action]; a.time) {
        const double left = *a.time - std::chrono::duration<double>(Clock::now() - start).count();
        if (left > 0) glfwWaitEventsTimeout(std::min(left, 0.05));
      }
    }
  }
  throw_if_interrupted();
  if (failure.empty() && next_action < script.size()) {
    const ScriptAction& a = script[next_action];
    if (!last) {
      // The user closed the window: their choice, but say what the script did not get to take.
      for (size_t i = next_action; i < script.size(); ++i)
        if (script[i].verb == "screenshot")
          spdlog::warn("{}: action {}'s screenshot {} was not taken: the window was closed first", opts.script.string(),
                       i, script[i].value.get<std::string>());
    } else {
      const std::string when = a.time ? fmt::format("time {} s", *a.time) : fmt::format("frame {}", a.frame.value_or(0));
      failure = fmt::format("{}: action {} ({}, {}) had not run when --frames {} ended the run", opts.script.string(),
                            next_action, describe(a), when, opts.frames);
    }
  }
  if (!last && !opts.screenshot.empty())
    spdlog::warn("--screenshot {} was not taken: the window was closed first", opts.screenshot.string());
  if (!opts.stats.empty()) {
    // "frames": the rendered frames, one per entry of the arrays; "passes": the loop passes (what
    // --frames and a script's "frame" count; a pass with nothing new to draw renders nothing).
    nlohmann::json j = {{"frames", st.frame_ms.size()}, {"passes", frame},      {"frame_ms", st.frame_ms},
                        {"interval_ms", st.interval_ms}, {"scale", st.scale}, {"scans", st.scans}};
    write_file_atomic(opts.stats, report_json_text(j));
  }
  if (!failure.empty()) throw Error(failure);
  return 0;
}

}  // namespace texel::view

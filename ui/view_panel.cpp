// The 3D view's state between frames: the scene drawn, the camera, the trace, the grab.
#include "ui/view_panel.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "ui/gui_settings.h"

namespace armlab::ui {

ViewPanel::ViewPanel(const std::vector<Eigen::Vector3d>* path_d, SendFn send)
    : path_d_(path_d), send_(std::move(send)) {
  trace_.assign(3000, Eigen::Vector3d::Zero());
  scene_.body_poses = &poses_;
  scene_.path_d = path_d_;
  scene_.trace = &trace_ordered_;
}

void ViewPanel::OnModel(const std::shared_ptr<const ArmModel>& model) {
  if (model == model_) return;
  model_ = model;
  data_ = std::make_unique<ArmData>(*model_);
  const int capsules = MakeMeshStandIns(*model_).links;
  model_note_ = capsules > 0 ? "no meshes: " + std::to_string(capsules) +
                                   " links drawn as capsules (sized from mass and inertia)"
                             : "";
  W_ = WorldFromBase(model_->gravity);
  floor_z_ = FloorBelow(*model_, W_);
  scene_.model = model_.get();
}

void ViewPanel::OnScenario(const std::vector<Eigen::Vector3d>& path_d) {
  ClearTrace();
  last_t_ = -1.0;
  if (path_d.empty()) return;
  // Aim the camera at the middle of the desired path.
  Eigen::Vector3d lo = path_d[0], hi = lo;
  for (const auto& p : path_d) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  // Between the base and the path's centre, so that both the arm and the path are framed.
  camera_.target = W_ * (0.6 * (lo + hi) / 2).cast<float>();
  camera_.distance = 0.95f;
}

void ViewPanel::ClearTrace() {
  trace_head_ = 0;
  trace_ordered_.clear();
}

void ViewPanel::SetRect(const ImVec4& rect, float ui_scale) {
  x0_ = rect.x;
  y0_ = rect.y;
  x1_ = rect.z;
  y1_ = rect.w;
  ui_scale_ = ui_scale;
}

void ViewPanel::Update(const Snapshot& snap, const Eigen::VectorXd* ghost_q) {
  if (!model_) return;
  if (snap.q.size() != model_->dof()) return;  // a snapshot of the previous session
  Eigen::VectorXd q = snap.q;
  ForwardKinematics(*model_, *data_, q);
  poses_ = data_->oMb;
  scene_.ee = data_->oMtip;
  scene_.target.linear() = snap.R_d;
  scene_.target.translation() = snap.p_d;
  scene_.show_trace = show_trace_;
  scene_.show_path = show_path_;
  scene_.show_body_frames = show_frames_;
  AddArrows(snap);
  // EE trace: a ring sampled once per frame while the time advances.
  if (snap.t != last_t_ && snap.tick > 0) {
    trace_[trace_head_ % trace_.size()] = snap.p;
    ++trace_head_;
    last_t_ = snap.t;
  }
  trace_ordered_.clear();
  const size_t n = std::min(trace_head_, trace_.size());
  for (size_t i = trace_head_ - n; i < trace_head_; ++i)
    trace_ordered_.push_back(trace_[i % trace_.size()]);
  if (ghost_q && ghost_q->size() == model_->dof()) {
    ForwardKinematics(*model_, *data_, *ghost_q);
    ghost_ = data_->oMb;
    scene_.ghost_poses = &ghost_;
  } else {
    scene_.ghost_poses = nullptr;
  }
}

// The tip force's arrow, and the grab spring's.
void ViewPanel::AddArrows(const Snapshot& snap) {
  scene_.arrows.clear();
  if (snap.f_ext.norm() > 1e-9) {
    Arrow a;
    a.vector = snap.f_ext;
    a.origin = snap.p - snap.f_ext * scene_.force_scale;
    scene_.arrows.push_back(a);
  }
  // The grab spring: from the grabbed point to the cursor ray (its extension; the force is
  // stiffness times it), while Ctrl + right-drag holds a link.
  if (grab_.active && grab_.body >= 0 && static_cast<size_t>(grab_.body) < poses_.size()) {
    const Eigen::Vector3d p = poses_[static_cast<size_t>(grab_.body)] * grab_.point;
    const Eigen::Vector3d on_ray = grab_.origin + grab_.dir * grab_.dir.dot(p - grab_.origin);
    Arrow a;
    a.origin = p;
    a.vector = (on_ray - p) / scene_.force_scale;  // drawn at its length
    grab_stretch_m_ = (on_ray - p).norm();
    a.rgba = Eigen::Vector4f(0.95f, 0.3f, 0.85f, 1.f);
    scene_.arrows.push_back(a);
  }
}

std::vector<double> ViewPanel::LowestZ(const std::vector<Eigen::Isometry3d>& poses) const {
  std::vector<double> out;
  if (!model_ || poses.size() != model_->bodies.size()) return out;
  const MeshStandIns stand_ins = MakeMeshStandIns(*model_);
  Eigen::Isometry3d world = Eigen::Isometry3d::Identity();
  world.linear() = W_.cast<double>();
  for (size_t i = 0; i < poses.size(); ++i) {
    const Eigen::Isometry3d body = world * poses[i];
    double z = std::numeric_limits<double>::infinity();
    for (const Geometry& g : model_->bodies[i].visuals) z = std::min(z, LowestPoint(g, body));
    if (i < stand_ins.bodies.size())
      for (const Geometry& g : stand_ins.bodies[i]) z = std::min(z, LowestPoint(g, body));
    out.push_back(z);
  }
  return out;
}

std::vector<ViewPanel::BodyOnScreen> ViewPanel::BodiesOnScreen() const {
  std::vector<BodyOnScreen> out;
  if (!model_ || poses_.size() != model_->bodies.size()) return out;
  const MeshStandIns stand_ins = MakeMeshStandIns(*model_);
  for (size_t i = 0; i < model_->bodies.size(); ++i) {
    std::vector<Geometry> all = model_->bodies[i].visuals;
    if (i < stand_ins.bodies.size())
      all.insert(all.end(), stand_ins.bodies[i].begin(), stand_ins.bodies[i].end());
    const Geometry* best = nullptr;
    for (const Geometry& g : all) {
      if (g.kind != Geometry::Kind::kMesh && (!best || g.size.norm() > best->size.norm()))
        best = &g;
    }
    if (!best) continue;
    float x = 0.f, y = 0.f;
    if (!ToScreen(poses_[i] * best->origin.translation(), &x, &y)) continue;
    out.push_back({model_->bodies[i].name, static_cast<int>(i), x, y});
  }
  return out;
}

// Beside the body nearest its tip that is inside the view, in its orange.
void ViewPanel::LabelGhost() {
  ghost_label_ = {};
  if (!scene_.ghost_poses || ghost_.empty()) return;
  float x = 0.f, y = 0.f;
  bool inside = false;
  for (size_t i = ghost_.size(); i-- > 0 && !inside;) {
    inside = ToScreen(ghost_[i].translation(), &x, &y) && x >= x0_ && x <= x1_ - 80.f &&
             y >= y0_ + 20.f && y <= y1_ - 20.f;
  }
  if (!inside) return;
  const char* text = "measured";
  const float fs = ImGui::GetFontSize();
  ImDrawList* dl = ImGui::GetBackgroundDrawList();
  const ImVec2 at(x + 0.5f * fs, y - 0.5f * fs), size = ImGui::CalcTextSize(text);
  dl->AddRectFilled(ImVec2(at.x - 2, at.y - 1), ImVec2(at.x + size.x + 2, at.y + size.y + 1),
                    IM_COL32(20, 22, 26, 170), 3.f);
  dl->AddText(at, IM_COL32(255, 170, 60, 255), text);
  ghost_label_ = {text, at.x, at.y, at.x + size.x, at.y + size.y};
}

bool ViewPanel::ToScreen(const Eigen::Vector3d& p_base, float* x, float* y) const {
  const float w = x1_ - x0_, h = y1_ - y0_;
  if (w < 1.f || h < 1.f) return false;
  const Eigen::Matrix4f pv = camera_.Projection(w / h) * camera_.View();
  const Eigen::Vector3f p = W_ * p_base.cast<float>();
  const Eigen::Vector4f c = pv * Eigen::Vector4f(p.x(), p.y(), p.z(), 1.f);
  if (c.w() <= 1e-6f) return false;  // behind the camera
  *x = x0_ + 0.5f * (c.x() / c.w() + 1.f) * w;
  *y = y0_ + 0.5f * (1.f - c.y() / c.w()) * h;
  return true;
}

void ViewPanel::DrawMenuItems() {
  ImGui::MenuItem("Desired path", nullptr, &show_path_);
  ImGui::MenuItem("End-effector trace", nullptr, &show_trace_);
  ImGui::MenuItem("Target frame", nullptr, &scene_.show_target);
  ImGui::MenuItem("End-effector frame", nullptr, &scene_.show_ee);
  ImGui::MenuItem("Base frame", nullptr, &scene_.show_base);
  ImGui::MenuItem("Body frames", nullptr, &show_frames_);
  ImGui::MenuItem("Floor grid", nullptr, &scene_.show_grid);
  if (ImGui::MenuItem("Reset camera")) {
    const Eigen::Vector3f t = camera_.target;
    camera_ = OrbitCamera{};
    camera_.target = t;
  }
}

void ViewPanel::DrawGrabStatus(const Snapshot& snap) {
  grab_force_shown_N_ = -1.0;
  if (grab_.active && model_ && grab_.body >= 0 &&
      static_cast<size_t>(grab_.body) < model_->bodies.size()) {
    // Running: the force the last tick applied. Paused (no tick applies it) or before the
    // loop's first tick with it: the spring's force at the drawn pose, stiffness times the
    // arrow's length, what the next tick will apply (Session's ApplyWrenches, the same pose).
    const double k = snap.disturbance[static_cast<size_t>(Disturbance::kGrabStiffness)];
    const bool live = !snap.paused && snap.link_body == grab_.body;
    grab_force_shown_N_ = live ? snap.f_link.norm() : k * grab_stretch_m_;
    ImGui::TextColored(ImVec4(0.95f, 0.45f, 0.9f, 1), "pulling %s: %.1f N (%.0f N/m)%s",
                       model_->bodies[static_cast<size_t>(grab_.body)].name.c_str(),
                       grab_force_shown_N_, k, live ? "" : ", applied when it runs");
  } else if (grab_missed_) {
    ImGui::TextColored(ImVec4(0.95f, 0.45f, 0.9f, 1), "Ctrl + right-drag: no link there");
  }
}

void ViewPanel::Load(const GuiSettings& g) {
  if (g.show_path) show_path_ = *g.show_path;
  if (g.show_trace) show_trace_ = *g.show_trace;
  if (g.show_body_frames) show_frames_ = *g.show_body_frames;
  if (g.show_grid) scene_.show_grid = *g.show_grid;
  if (g.camera_azimuth) camera_.azimuth = static_cast<float>(*g.camera_azimuth);
  if (g.camera_elevation) camera_.elevation = static_cast<float>(*g.camera_elevation);
  if (g.camera_distance) camera_.distance = static_cast<float>(*g.camera_distance);
}

void ViewPanel::Save(nlohmann::json* j) const {
  (*j)["show_path"] = show_path_;
  (*j)["show_trace"] = show_trace_;
  (*j)["show_body_frames"] = show_frames_;
  (*j)["show_grid"] = scene_.show_grid;
  (*j)["camera"] = {{"azimuth", camera_.azimuth},
                    {"elevation", camera_.elevation},
                    {"distance", camera_.distance}};
}

// The ray through the display pixel (x, y), in the arm's base frame.
bool ViewPanel::RayAt(float x, float y, Eigen::Vector3d* origin, Eigen::Vector3d* dir) const {
  const float w = x1_ - x0_, h = y1_ - y0_;
  if (w < 1.f || h < 1.f) return false;
  const float nx = 2.f * (x - x0_) / w - 1.f;
  const float ny = 1.f - 2.f * (y - y0_) / h;
  Eigen::Vector3f o, d;
  CursorRay(camera_, w / h, nx, ny, &o, &d);
  *origin = (W_.transpose() * o).cast<double>();
  *dir = (W_.transpose() * d).cast<double>().normalized();
  return origin->allFinite() && dir->allFinite();
}

// The ray under the mouse, in the arm's base frame.
bool ViewPanel::CursorRayBase(Eigen::Vector3d* origin, Eigen::Vector3d* dir) const {
  const ImGuiIO& io = ImGui::GetIO();
  return RayAt(io.MousePos.x, io.MousePos.y, origin, dir);
}

// The link under the cursor in the poses drawn on screen (poses_, the last frame's), or, when
// the cursor is just beside a thin or moving link, the nearest one within kPickTolerancePx:
// rings of rays around the cursor, the first ring with a hit, its nearest hit.
PickHit ViewPanel::PickAtCursor(float* offset_px) const {
  PickHit best;
  *offset_px = 0.f;
  if (!model_ || poses_.size() != model_->bodies.size()) return best;
  const MeshStandIns stand_ins = MakeMeshStandIns(*model_);
  const ImVec2 c = ImGui::GetIO().MousePos;
  const float tol = kPickTolerancePx * std::max(1.f, ui_scale_);
  constexpr int kRings = 4, kRays = 12;
  for (int ring = 0; ring <= kRings && best.body < 0; ++ring) {
    const float r = tol * static_cast<float>(ring) / kRings;
    for (int k = 0; k < (ring == 0 ? 1 : kRays); ++k) {
      const float a = 6.2831853f * static_cast<float>(k) / kRays;
      Eigen::Vector3d o, d;
      if (!RayAt(c.x + r * std::cos(a), c.y + r * std::sin(a), &o, &d)) return best;
      const PickHit hit = PickBody(*model_, stand_ins, poses_, o, d);
      if (hit.body >= 0 && (best.body < 0 || hit.distance < best.distance)) {
        best = hit;
        *offset_px = r;
      }
    }
  }
  return best;
}

void ViewPanel::StartGrab(bool ctrl_right) {
  if (!ctrl_right) return;
  const PickHit hit = PickAtCursor(&grab_pick_px_);
  grab_missed_ = hit.body < 0;
  if (hit.body >= 0) {
    grab_.active = true;
    grab_.body = hit.body;
    grab_.point = poses_[static_cast<size_t>(hit.body)].inverse() * hit.point;
  }
}

void ViewPanel::SendGrab() {
  if (!grab_.active) return;
  const ImGuiIO& io = ImGui::GetIO();
  Command c;
  c.type = CommandType::kGrab;
  if (!io.MouseDown[1]) {
    grab_.active = false;
    c.index = -1;
  } else {
    CursorRayBase(&grab_.origin, &grab_.dir);
    c.index = grab_.body;
    for (int i = 0; i < 3; ++i) {
      c.vec[static_cast<size_t>(i)] = grab_.point[i];
      c.vec[static_cast<size_t>(3 + i)] = grab_.origin[i];
      c.vec[static_cast<size_t>(6 + i)] = grab_.dir[i];
    }
  }
  send_(c);
}

void ViewPanel::HandleMouse() {
  ImGuiIO& io = ImGui::GetIO();
  const bool in_view =
      io.MousePos.x >= x0_ && io.MousePos.y >= y0_ && io.MousePos.x <= x1_ && io.MousePos.y <= y1_;
  // Ctrl + right-drag on a link: a spring from the grabbed point to the cursor ray (the loop
  // applies it every tick), released with the button. It never pans the camera, also when it
  // finds no link (the overlay then says so).
  const bool ctrl_right = ImGui::IsMouseClicked(1) && io.KeyCtrl && !io.WantCaptureMouse && in_view;
  StartGrab(ctrl_right);
  if (!io.MouseDown[1]) grab_missed_ = false;
  SendGrab();
  for (int b = 0; b < 3; ++b) {
    if (ImGui::IsMouseClicked(b) && !io.WantCaptureMouse && in_view && !grab_.active &&
        !(b == 1 && ctrl_right))
      dragging_[b] = true;
    if (!io.MouseDown[b]) dragging_[b] = false;
  }
  const ImVec2 d = io.MouseDelta;
  if (dragging_[0] && !io.KeyShift) camera_.Orbit(d.x, d.y);
  if (dragging_[1] || dragging_[2] || (dragging_[0] && io.KeyShift)) {
    camera_.Pan(d.x, d.y, y1_ - y0_);
  }
  if (!io.WantCaptureMouse && in_view && io.MouseWheel != 0.f) camera_.Zoom(io.MouseWheel);
}

}  // namespace armlab::ui

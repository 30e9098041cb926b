// The 3D view: what it draws (the arm at the snapshot's joints, the robot link's measured arm as
// a ghost, the desired path, the tip's trace, the target and tip frames, the force arrows), its
// orbit camera, and the mouse on it (orbit, pan, zoom; Ctrl + right-drag pulls a link through a
// spring, sent as a kGrab command). It owns the view's state
// between frames; LabUi places it (its rectangle, every frame), gives it the scene's model and
// the measured joints, and sends its commands. Besides the ghost's label it draws only what LabUi
// asks of it inside LabUi's windows: its View-menu items and its lines of the overlay.
#pragma once

#include <imgui.h>

#include <Eigen/Geometry>
#include <functional>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "engine/model/dynamics.h"
#include "engine/model/model.h"
#include "ui/exchange/snapshot.h"
#include "ui/viewport.h"

namespace armlab::ui {

struct GuiSettings;

class ViewPanel {
 public:
  using SendFn = std::function<void(const Command&)>;
  // path_d: the desired path drawn (the lab's scene information keeps it); send: a command to
  // the loop (the lab's queue).
  ViewPanel(const std::vector<Eigen::Vector3d>* path_d, SendFn send);

  // The scene's model (the session's true model); nothing happens when it is the one drawn.
  void OnModel(const std::shared_ptr<const ArmModel>& model);
  // A new scenario: the trace starts again, the camera aims between the base and the middle of
  // its desired path.
  void OnScenario(const std::vector<Eigen::Vector3d>& path_d);
  void ClearTrace();  // the tip's trace starts again (a new scenario, a new run, a branch)
  // Where the view is this frame (display pixels x0 y0 x1 y1) and the UI scale (the pick's
  // tolerance grows with it).
  void SetRect(const ImVec4& rect, float ui_scale);
  // Orbit, pan, zoom and Ctrl + right-drag (call once a frame, after SetRect).
  void HandleMouse();
  // The poses drawn at the snapshot's joints, the arrows, the trace; the ghost arm at
  // `ghost_q` (the measured joints; nullptr: none).
  void Update(const Snapshot& snap, const Eigen::VectorXd* ghost_q);
  // The ghost arm's label, "measured", beside it over the 3D view (under the panels).
  void LabelGhost();
  // The View menu's items of the 3D view (what it shows, Reset camera).
  void DrawMenuItems();
  // The overlay's line on the grab ("pulling LINK: F N", "no link there"; none: nothing).
  void DrawGrabStatus(const Snapshot& snap);
  // gui.json: what it shows and the camera.
  void Load(const GuiSettings& g);
  void Save(nlohmann::json* j) const;

  const Scene& scene() const { return scene_; }
  const ArmModel* model() const { return model_.get(); }
  const OrbitCamera& camera() const { return camera_; }
  const std::string& model_note() const { return model_note_; }  // "no meshes: 8 links ..."
  // The floor grid's height (world z, m; z up, the base at 0): under the lowest point any pose
  // of the model can reach (FloorBelow, viewport.h). The app gives it to the renderer.
  float floor_z() const { return floor_z_; }
  // The lowest point (world z, m) of each body of the live arm and of the ghost arm as drawn
  // this frame (empty: none drawn).
  std::vector<double> ArmLowestZ() const { return LowestZ(poses_); }
  std::vector<double> GhostLowestZ() const {
    return scene_.ghost_poses ? LowestZ(ghost_) : std::vector<double>{};
  }
  bool grabbing() const { return grab_.active; }
  int grab_body() const { return grab_.active ? grab_.body : -1; }
  // The overlay's "pulling LINK: F N" (-1 when it shows none) and its "no link there".
  double grab_force_shown_N() const { return grab_force_shown_N_; }
  bool grab_missed() const { return grab_missed_; }
  float grab_pick_px() const { return grab_pick_px_; }
  struct BodyOnScreen {
    std::string name;
    int index = -1;
    float x = 0.f, y = 0.f;
  };
  // Where each drawn body shows in the window (display pixels): the centre of its largest
  // geometry, projected. Empty before the first frame.
  std::vector<BodyOnScreen> BodiesOnScreen() const;
  struct GhostLabel {
    std::string text;
    float x0 = 0.f, y0 = 0.f, x1 = 0.f, y1 = 0.f;
  };
  const GhostLabel& ghost_label() const { return ghost_label_; }

 private:
  bool CursorRayBase(Eigen::Vector3d* origin, Eigen::Vector3d* dir) const;
  bool RayAt(float x, float y, Eigen::Vector3d* origin, Eigen::Vector3d* dir) const;
  // A base-frame point's display pixel in the 3D view; false behind the camera.
  bool ToScreen(const Eigen::Vector3d& p_base, float* x, float* y) const;
  // Ctrl + right-click's link; *offset_px: how far from the cursor its ray was.
  PickHit PickAtCursor(float* offset_px) const;
  void StartGrab(bool ctrl_right);  // Ctrl + right-click: the link under the cursor, if any
  void SendGrab();                  // the spring's command while it is held, its release
  void AddArrows(const Snapshot& snap);
  std::vector<double> LowestZ(const std::vector<Eigen::Isometry3d>& poses) const;

  const std::vector<Eigen::Vector3d>* path_d_;
  SendFn send_;
  std::shared_ptr<const ArmModel> model_;
  std::unique_ptr<ArmData> data_;
  Eigen::Matrix3f W_ = Eigen::Matrix3f::Identity();  // world from base
  std::string model_note_;
  float floor_z_ = -0.55f;
  OrbitCamera camera_;
  Scene scene_;
  std::vector<Eigen::Isometry3d> poses_, ghost_;
  std::vector<Eigen::Vector3d> trace_;
  size_t trace_head_ = 0;
  std::vector<Eigen::Vector3d> trace_ordered_;
  double last_t_ = -1.0;  // the snapshot time of the trace's last point
  bool show_trace_ = true, show_path_ = true, show_frames_ = false;
  float x0_ = 0.f, y0_ = 0.f, x1_ = 1.f, y1_ = 1.f;  // the view's rectangle (display pixels)
  float ui_scale_ = 1.f;
  bool dragging_[3] = {false, false, false};  // the mouse buttons dragging the camera
  GhostLabel ghost_label_;
  static constexpr float kPickTolerancePx = 12.f;  // at UI scale 1
  float grab_pick_px_ = 0.f;                       // the last grab's ray, pixels from the cursor
  double grab_stretch_m_ = 0.0;       // the spring's length at the drawn pose (the arrow)
  double grab_force_shown_N_ = -1.0;  // as the overlay last said it
  bool grab_missed_ = false;  // the Ctrl + right-click found no link (while the button is down)
  // Ctrl + right-drag: the body grabbed, the point (body frame), the cursor ray (base frame).
  struct Grab {
    bool active = false;
    int body = -1;
    Eigen::Vector3d point = Eigen::Vector3d::Zero();
    Eigen::Vector3d origin = Eigen::Vector3d::Zero(), dir = Eigen::Vector3d::UnitX();
  } grab_;
};

}  // namespace armlab::ui

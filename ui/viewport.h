// The 3D viewport: the arm drawn from its URDF visual geometry (boxes, cylinders, spheres,
// capsules), shaded and lit, with a floor grid, the base frame, the desired Cartesian path, the
// end effector's trace, target and end-effector triads, and an arrow for an external force.
// OpenGL 3.3 core; the caller owns the context. Poses are in the arm's base frame; the view is
// rotated so that "up" is opposite gravity (the D-H base frame of the R7F has z0 horizontal).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "engine/model/model.h"

namespace armlab::ui {

// Rotation from the arm's base frame to the drawn world (z up = -gravity, x as close to the
// base x as possible).
Eigen::Matrix3f WorldFromBase(const Eigen::Vector3d& gravity_base);

// The lab draws no mesh files (noid.urdf's visuals are meshes it does not have). Stand-ins for
// bodies whose visuals include a mesh: one capsule from the body's joint origin to the next
// joint's origin (the tip frame for the last body; a sphere when they coincide), its radius
// from the body's mass and inertia (viewport.cpp); the base, when it has a mesh, a torso up to
// the first joint's height and a bar across to the first joint.
struct MeshStandIns {
  std::vector<Geometry> base;
  std::vector<std::vector<Geometry>> bodies;  // one list per body (empty: none needed)
  int links = 0;                              // bodies and base given stand-ins
};
MeshStandIns MakeMeshStandIns(const ArmModel& model);

// The lowest point (world z, m) of a geometry drawn on a body at `body_world` (the body's pose
// in the drawn world, world from base times oMb); +inf for a mesh (not drawn).
double LowestPoint(const Geometry& g, const Eigen::Isometry3d& body_world);

// The floor grid's height (world z, m; the base at 0): 0.55 m below the base, or lower: 5 cm
// under the lowest point the arm reaches within its joint limits (its drawn geometry, stand-ins
// included, over the corners of the limits' box and 3000 poses within it). The base frame of
// the paper's arm is its shoulder, and some of its poses within the real arm's limits hang
// 0.57 m down: through a grid at 0.55 m (the robot link's measured ghost does, clamped there).
float FloorBelow(const ArmModel& model, const Eigen::Matrix3f& world_from_base);

struct OrbitCamera {
  Eigen::Vector3f target{0.f, 0.f, 0.f};                     // world frame (z up)
  float azimuth = 0.9f, elevation = 0.35f, distance = 1.4f;  // rad, rad, m
  float fov_y = 0.75f;                                       // rad

  Eigen::Vector3f Eye() const;
  Eigen::Matrix4f View() const;
  Eigen::Matrix4f Projection(float aspect) const;
  void Orbit(float dx_px, float dy_px);
  void Pan(float dx_px, float dy_px, float viewport_h_px);
  void Zoom(float wheel);
};

// The ray through a point of the view (ndc_x, ndc_y in [-1, 1], y up) for a viewport of this
// aspect (w / h): its origin (the eye) and unit direction, world frame.
void CursorRay(const OrbitCamera& cam, float aspect, float ndc_x, float ndc_y,
               Eigen::Vector3f* origin, Eigen::Vector3f* dir);

// The first drawn body a ray hits (base frame, unit direction): the model's visuals (boxes,
// cylinders, spheres, capsules) and its stand-ins, at the poses drawn. body -1: none.
struct PickHit {
  int body = -1;
  double distance = 0.0;                            // along the ray (m)
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // base frame
};
PickHit PickBody(const ArmModel& model, const MeshStandIns& stand_ins,
                 const std::vector<Eigen::Isometry3d>& body_poses, const Eigen::Vector3d& origin,
                 const Eigen::Vector3d& dir);

struct Arrow {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero(), vector = Eigen::Vector3d::Zero();  // base frame
  Eigen::Vector4f rgba{1.f, 0.35f, 0.1f, 1.f};
};

// Everything drawn in one frame (base-frame quantities).
struct Scene {
  const ArmModel* model = nullptr;
  const std::vector<Eigen::Isometry3d>* body_poses = nullptr;   // oMb, one per body
  const std::vector<Eigen::Isometry3d>* ghost_poses = nullptr;  // optional second arm
  // The ghost's colour: the link panel's "measured" orange, translucent (labelled "measured").
  Eigen::Vector4f ghost_rgba{1.f, 0.67f, 0.24f, 0.35f};
  // Their shadows on the floor grid (opaque, unlit): the arm's, the ghost's in a dim orange.
  Eigen::Vector4f shadow_rgba{0.07f, 0.075f, 0.085f, 1.f};
  Eigen::Vector4f ghost_shadow_rgba{0.26f, 0.16f, 0.06f, 1.f};
  const std::vector<Eigen::Vector3d>* path_d = nullptr;  // desired path
  const std::vector<Eigen::Vector3d>* trace = nullptr;   // actual EE trace (oldest first)
  Eigen::Isometry3d ee = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  bool show_target = true, show_ee = true, show_base = true, show_grid = true;
  bool show_path = true, show_trace = true, show_body_frames = false;
  std::vector<Arrow> arrows;
  float force_scale = 0.01f;  // m per N
};

class ViewportRenderer {
 public:
  ViewportRenderer() = default;
  ViewportRenderer(const ViewportRenderer&) = delete;
  ViewportRenderer& operator=(const ViewportRenderer&) = delete;
  ~ViewportRenderer();

  // Compiles shaders and builds meshes; needs a current GL 3.3 core context. False on failure
  // (the reason in error()).
  bool Init();
  const char* error() const { return error_; }
  // Base frame -> world (z up = -gravity). Floor at world z = floor_z.
  void SetWorld(const Eigen::Vector3d& gravity_base, float floor_z);
  const Eigen::Matrix3f& world_from_base() const { return W_; }
  // Links of the last drawn model drawn as capsules because their visuals are meshes (0: none).
  int capsule_links() const { return stand_ins_.links; }

  // Draws into the framebuffer rectangle (pixels, origin bottom-left).
  void Render(const Scene& scene, const OrbitCamera& cam, int x, int y, int w, int h);

 private:
  struct Mesh {
    unsigned vao = 0, vbo = 0, ebo = 0;
    int count = 0;
  };
  Mesh MakeMesh(const std::vector<float>& vn, const std::vector<uint32_t>& idx);
  void DrawMesh(const Mesh& m, const Eigen::Matrix4f& model, const Eigen::Vector4f& rgba);
  // rgba: instead of the geometry's colour (the ghost arm's tint).
  void DrawGeometry(const Geometry& g, const Eigen::Isometry3d& body, float alpha_scale,
                    const Eigen::Vector4f* rgba = nullptr);
  void DrawTranslucent(const Scene& scene);  // the target and the ghost arm, last
  void DrawShadows(const Scene& scene);      // on the floor, after the grid
  void DrawArrow(const Eigen::Vector3f& from_w, const Eigen::Vector3f& vec_w, float radius,
                 const Eigen::Vector4f& rgba);
  void DrawTriad(const Eigen::Isometry3d& pose_base, float length, float radius, float alpha);
  void DrawLines(const std::vector<float>& xyzrgba, unsigned mode);

  bool ok_ = false;
  const char* error_ = "";
  unsigned mesh_prog_ = 0, line_prog_ = 0;
  int u_mvp_ = -1, u_model_ = -1, u_color_ = -1, u_eye_ = -1, u_light_ = -1, u_flat_ = -1;
  int u_line_mvp_ = -1;
  Mesh cylinder_, sphere_, box_, cone_, shaft_;
  unsigned line_vao_ = 0, line_vbo_ = 0;
  size_t line_capacity_ = 0;
  Eigen::Matrix4f view_proj_ = Eigen::Matrix4f::Identity();
  Eigen::Matrix4f flatten_ = Eigen::Matrix4f::Identity();  // world onto the floor (shadows)
  Eigen::Vector3f eye_ = Eigen::Vector3f::Zero();
  Eigen::Matrix3f W_ = Eigen::Matrix3f::Identity();
  float floor_z_ = -0.5f;
  std::vector<float> scratch_;
  const ArmModel* stand_in_model_ = nullptr;  // the model stand_ins_ were made for
  std::string stand_in_source_;
  MeshStandIns stand_ins_;
};

}  // namespace armlab::ui

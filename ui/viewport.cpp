#include "ui/viewport.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/model/dynamics.h"
#include "ui/gl.h"

namespace armlab::ui {
namespace {

constexpr float kPi = 3.14159265358979f;

const char* kMeshVs = R"(#version 330 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_nrm;
uniform mat4 u_mvp;
uniform mat4 u_model;
out vec3 v_pos;
out vec3 v_nrm;
void main() {
  vec4 w = u_model * vec4(a_pos, 1.0);
  v_pos = w.xyz;
  v_nrm = mat3(u_model) * a_nrm;  // models carry only uniform or axis-aligned scale per mesh
  gl_Position = u_mvp * vec4(a_pos, 1.0);
})";

const char* kMeshFs = R"(#version 330 core
in vec3 v_pos;
in vec3 v_nrm;
uniform vec4 u_color;
uniform vec3 u_eye;
uniform vec3 u_light;
uniform float u_flat;  // 1: u_color unlit (the shadows on the floor)
out vec4 o_color;
void main() {
  if (u_flat > 0.5) {
    o_color = u_color;
    return;
  }
  vec3 n = normalize(v_nrm);
  vec3 v = normalize(u_eye - v_pos);
  if (dot(n, v) < 0.0) n = -n;
  vec3 l = normalize(u_light);
  float hemi = 0.5 + 0.5 * n.z;
  vec3 ambient = mix(vec3(0.18, 0.17, 0.16), vec3(0.36, 0.38, 0.42), hemi);
  float diff = max(dot(n, l), 0.0);
  vec3 h = normalize(l + v);
  float spec = pow(max(dot(n, h), 0.0), 48.0) * 0.35;
  float fill = max(dot(n, normalize(vec3(-0.4, -0.6, 0.3))), 0.0) * 0.25;
  vec3 c = u_color.rgb * (ambient + 0.75 * diff + fill) + vec3(spec);
  float rim = pow(1.0 - max(dot(n, v), 0.0), 3.0) * 0.12;
  o_color = vec4(c + rim, u_color.a);
})";

const char* kLineVs = R"(#version 330 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec4 a_col;
uniform mat4 u_mvp;
out vec4 v_col;
void main() {
  v_col = a_col;
  gl_Position = u_mvp * vec4(a_pos, 1.0);
})";

const char* kLineFs = R"(#version 330 core
in vec4 v_col;
out vec4 o_color;
void main() { o_color = v_col; })";

unsigned Compile(unsigned type, const char* src, const char** err) {
  const unsigned s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    static char log[1024];
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    *err = log;
    glDeleteShader(s);
    return 0;
  }
  return s;
}

unsigned Link(const char* vs, const char* fs, const char** err) {
  const unsigned v = Compile(GL_VERTEX_SHADER, vs, err);
  const unsigned f = Compile(GL_FRAGMENT_SHADER, fs, err);
  if (!v || !f) return 0;
  const unsigned p = glCreateProgram();
  glAttachShader(p, v);
  glAttachShader(p, f);
  glLinkProgram(p);
  glDeleteShader(v);
  glDeleteShader(f);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    static char log[1024];
    glGetProgramInfoLog(p, sizeof log, nullptr, log);
    *err = log;
    return 0;
  }
  return p;
}

void Push(std::vector<float>& vn, const Eigen::Vector3f& p, const Eigen::Vector3f& n) {
  vn.insert(vn.end(), {p.x(), p.y(), p.z(), n.x(), n.y(), n.z()});
}

// Unit cylinder: radius 1, z in [-0.5, 0.5], with caps.
void CylinderMesh(int seg, std::vector<float>& vn, std::vector<uint32_t>& idx) {
  for (int i = 0; i <= seg; ++i) {
    const float a = 2 * kPi * i / seg, c = std::cos(a), s = std::sin(a);
    Push(vn, {c, s, -0.5f}, {c, s, 0});
    Push(vn, {c, s, 0.5f}, {c, s, 0});
  }
  for (uint32_t i = 0; i < static_cast<uint32_t>(seg); ++i) {
    const uint32_t k = 2 * i;
    idx.insert(idx.end(), {k, k + 2, k + 1, k + 1, k + 2, k + 3});
  }
  for (int cap = 0; cap < 2; ++cap) {
    const float z = cap ? 0.5f : -0.5f;
    const uint32_t center = static_cast<uint32_t>(vn.size() / 6);
    Push(vn, {0, 0, z}, {0, 0, cap ? 1.f : -1.f});
    for (int i = 0; i <= seg; ++i) {
      const float a = 2 * kPi * i / seg;
      Push(vn, {std::cos(a), std::sin(a), z}, {0, 0, cap ? 1.f : -1.f});
    }
    for (uint32_t i = 0; i < static_cast<uint32_t>(seg); ++i) {
      if (cap) {
        idx.insert(idx.end(), {center, center + 1 + i, center + 2 + i});
      } else {
        idx.insert(idx.end(), {center, center + 2 + i, center + 1 + i});
      }
    }
  }
}

void SphereMesh(int seg, int rings, std::vector<float>& vn, std::vector<uint32_t>& idx) {
  for (int r = 0; r <= rings; ++r) {
    const float th = kPi * r / rings;
    for (int i = 0; i <= seg; ++i) {
      const float ph = 2 * kPi * i / seg;
      const Eigen::Vector3f n(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph),
                              std::cos(th));
      Push(vn, n, n);
    }
  }
  const uint32_t w = static_cast<uint32_t>(seg + 1);
  for (uint32_t r = 0; r < static_cast<uint32_t>(rings); ++r) {
    for (uint32_t i = 0; i < static_cast<uint32_t>(seg); ++i) {
      const uint32_t a = r * w + i, b = a + w;
      idx.insert(idx.end(), {a, b, a + 1, a + 1, b, b + 1});
    }
  }
}

void BoxMesh(std::vector<float>& vn, std::vector<uint32_t>& idx) {
  for (int axis = 0; axis < 3; ++axis) {
    for (int sgn = -1; sgn <= 1; sgn += 2) {
      Eigen::Vector3f n = Eigen::Vector3f::Zero();
      n[axis] = static_cast<float>(sgn);
      const Eigen::Vector3f u = Eigen::Vector3f::Unit((axis + 1) % 3),
                            v = Eigen::Vector3f::Unit((axis + 2) % 3);
      const uint32_t base = static_cast<uint32_t>(vn.size() / 6);
      for (int k = 0; k < 4; ++k) {
        const float su = (k == 1 || k == 2) ? 0.5f : -0.5f, sv = k >= 2 ? 0.5f : -0.5f;
        Push(vn, n * 0.5f + u * su + v * sv, n);
      }
      if (sgn > 0) {
        idx.insert(idx.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
      } else {
        idx.insert(idx.end(), {base, base + 2, base + 1, base, base + 3, base + 2});
      }
    }
  }
}

// Cone: base radius 1 at z = 0, apex at z = 1.
void ConeMesh(int seg, std::vector<float>& vn, std::vector<uint32_t>& idx) {
  const float k = 1.f / std::sqrt(2.f);
  for (int i = 0; i <= seg; ++i) {
    const float a = 2 * kPi * i / seg, c = std::cos(a), s = std::sin(a);
    Push(vn, {c, s, 0}, {c * k, s * k, k});
    Push(vn, {0, 0, 1}, {c * k, s * k, k});
  }
  for (uint32_t i = 0; i < static_cast<uint32_t>(seg); ++i) {
    const uint32_t j = 2 * i;
    idx.insert(idx.end(), {j, j + 2, j + 1});
  }
  const uint32_t center = static_cast<uint32_t>(vn.size() / 6);
  Push(vn, {0, 0, 0}, {0, 0, -1});
  for (int i = 0; i <= seg; ++i) {
    const float a = 2 * kPi * i / seg;
    Push(vn, {std::cos(a), std::sin(a), 0}, {0, 0, -1});
  }
  for (uint32_t i = 0; i < static_cast<uint32_t>(seg); ++i) {
    idx.insert(idx.end(), {center, center + 2 + i, center + 1 + i});
  }
}

// Rotation taking +z to unit vector d.
Eigen::Matrix3f AlignZ(const Eigen::Vector3f& d) {
  return Eigen::Quaternionf::FromTwoVectors(Eigen::Vector3f::UnitZ(), d).toRotationMatrix();
}

Eigen::Matrix4f Affine(const Eigen::Matrix3f& R, const Eigen::Vector3f& p,
                       const Eigen::Vector3f& s) {
  Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
  m.topLeftCorner<3, 3>() = R * s.asDiagonal();
  m.topRightCorner<3, 1>() = p;
  return m;
}

}  // namespace

Eigen::Vector3f OrbitCamera::Eye() const {
  const float ce = std::cos(elevation);
  return target + distance * Eigen::Vector3f(ce * std::cos(azimuth), ce * std::sin(azimuth),
                                             std::sin(elevation));
}

Eigen::Matrix4f OrbitCamera::View() const {
  const Eigen::Vector3f e = Eye();
  const Eigen::Vector3f f = (target - e).normalized();
  const Eigen::Vector3f s = f.cross(Eigen::Vector3f::UnitZ()).normalized();
  const Eigen::Vector3f u = s.cross(f);
  Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
  m.row(0).head<3>() = s;
  m.row(1).head<3>() = u;
  m.row(2).head<3>() = -f;
  m(0, 3) = -s.dot(e);
  m(1, 3) = -u.dot(e);
  m(2, 3) = f.dot(e);
  return m;
}

Eigen::Matrix4f OrbitCamera::Projection(float aspect) const {
  const float n = 0.01f, fa = 30.f, t = 1.f / std::tan(fov_y / 2);
  Eigen::Matrix4f p = Eigen::Matrix4f::Zero();
  p(0, 0) = t / aspect;
  p(1, 1) = t;
  p(2, 2) = (fa + n) / (n - fa);
  p(2, 3) = 2 * fa * n / (n - fa);
  p(3, 2) = -1;
  return p;
}

void OrbitCamera::Orbit(float dx, float dy) {
  azimuth -= dx * 0.008f;
  elevation = std::clamp(elevation + dy * 0.008f, -1.55f, 1.55f);
}

void OrbitCamera::Pan(float dx, float dy, float viewport_h) {
  const Eigen::Vector3f e = Eye(), f = (target - e).normalized();
  const Eigen::Vector3f s = f.cross(Eigen::Vector3f::UnitZ()).normalized(), u = s.cross(f);
  const float k = 2 * distance * std::tan(fov_y / 2) / std::max(viewport_h, 1.f);
  target += (-dx * s + dy * u) * k;
}

void OrbitCamera::Zoom(float wheel) {
  distance = std::clamp(distance * std::pow(0.88f, wheel), 0.05f, 20.f);
}

void CursorRay(const OrbitCamera& cam, float aspect, float ndc_x, float ndc_y,
               Eigen::Vector3f* origin, Eigen::Vector3f* dir) {
  const Eigen::Matrix4f inv = (cam.Projection(aspect) * cam.View()).inverse();
  const Eigen::Vector4f a = inv * Eigen::Vector4f(ndc_x, ndc_y, -1.f, 1.f);
  const Eigen::Vector4f b = inv * Eigen::Vector4f(ndc_x, ndc_y, 1.f, 1.f);
  *origin = cam.Eye();
  *dir = (b.head<3>() / b.w() - a.head<3>() / a.w()).normalized();
}

namespace {

// Nearest t > 0 where o + t d (local frame of the shape, d unit) enters the shape; inf: none.
constexpr double kMiss = std::numeric_limits<double>::infinity();

double HitSphere(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& c,
                 double r) {
  const Eigen::Vector3d oc = o - c;
  const double b = oc.dot(d), cc = oc.squaredNorm() - r * r, disc = b * b - cc;
  if (disc < 0) return kMiss;
  const double s = std::sqrt(disc);
  if (-b - s > 0) return -b - s;
  return -b + s > 0 ? -b + s : kMiss;  // from inside: the exit
}

// Side of a z-axis cylinder of radius r, |z| <= h (no caps).
double HitTube(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double r, double h) {
  const double a = d.x() * d.x() + d.y() * d.y();
  if (a < 1e-18) return kMiss;
  const double b = o.x() * d.x() + o.y() * d.y();
  const double c = o.x() * o.x() + o.y() * o.y() - r * r;
  const double disc = b * b - a * c;
  if (disc < 0) return kMiss;
  const double s = std::sqrt(disc);
  for (double t : {(-b - s) / a, (-b + s) / a}) {
    if (t > 0 && std::abs(o.z() + t * d.z()) <= h) return t;
  }
  return kMiss;
}

double HitCaps(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double r, double h) {
  if (std::abs(d.z()) < 1e-12) return kMiss;
  double best = kMiss;
  for (double z : {-h, h}) {
    const double t = (z - o.z()) / d.z();
    const Eigen::Vector3d p = o + t * d;
    if (t > 0 && p.x() * p.x() + p.y() * p.y() <= r * r) best = std::min(best, t);
  }
  return best;
}

double HitBox(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& half) {
  double t0 = -kMiss, t1 = kMiss;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(d[i]) < 1e-12) {
      if (std::abs(o[i]) > half[i]) return kMiss;
      continue;
    }
    double a = (-half[i] - o[i]) / d[i], b = (half[i] - o[i]) / d[i];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  if (t0 > t1 || t1 <= 0) return kMiss;
  return t0 > 0 ? t0 : t1;
}

double HitGeometry(const Geometry& g, const Eigen::Isometry3d& body, const Eigen::Vector3d& o_base,
                   const Eigen::Vector3d& d_base) {
  const Eigen::Isometry3d T = (body * g.origin).inverse();
  const Eigen::Vector3d o = T * o_base, d = T.linear() * d_base;
  const double r = g.size.x(), h = g.size.y() / 2;
  switch (g.kind) {
    case Geometry::Kind::kBox:
      return HitBox(o, d, g.size / 2);
    case Geometry::Kind::kCylinder:
      return std::min(HitTube(o, d, r, h), HitCaps(o, d, r, h));
    case Geometry::Kind::kSphere:
      return HitSphere(o, d, Eigen::Vector3d::Zero(), r);
    case Geometry::Kind::kCapsule:
      return std::min({HitTube(o, d, r, h), HitSphere(o, d, Eigen::Vector3d(0, 0, h), r),
                       HitSphere(o, d, Eigen::Vector3d(0, 0, -h), r)});
    case Geometry::Kind::kMesh:
      break;
  }
  return kMiss;
}

}  // namespace

PickHit PickBody(const ArmModel& model, const MeshStandIns& stand_ins,
                 const std::vector<Eigen::Isometry3d>& poses, const Eigen::Vector3d& origin,
                 const Eigen::Vector3d& dir) {
  PickHit hit;
  double best = kMiss;
  for (size_t i = 0; i < model.bodies.size() && i < poses.size(); ++i) {
    auto test = [&](const std::vector<Geometry>& list) {
      for (const Geometry& g : list) {
        const double t = HitGeometry(g, poses[i], origin, dir);
        if (t < best) {
          best = t;
          hit.body = static_cast<int>(i);
        }
      }
    };
    test(model.bodies[i].visuals);
    if (i < stand_ins.bodies.size()) test(stand_ins.bodies[i]);
  }
  if (hit.body >= 0) {
    hit.distance = best;
    hit.point = origin + best * dir;
  }
  return hit;
}

ViewportRenderer::~ViewportRenderer() {
  if (!ok_) return;
  for (Mesh* m : {&cylinder_, &sphere_, &box_, &cone_, &shaft_}) {
    glDeleteVertexArrays(1, &m->vao);
    glDeleteBuffers(1, &m->vbo);
    glDeleteBuffers(1, &m->ebo);
  }
  glDeleteVertexArrays(1, &line_vao_);
  glDeleteBuffers(1, &line_vbo_);
  glDeleteProgram(mesh_prog_);
  glDeleteProgram(line_prog_);
}

ViewportRenderer::Mesh ViewportRenderer::MakeMesh(const std::vector<float>& vn,
                                                  const std::vector<uint32_t>& idx) {
  Mesh m;
  glGenVertexArrays(1, &m.vao);
  glGenBuffers(1, &m.vbo);
  glGenBuffers(1, &m.ebo);
  glBindVertexArray(m.vao);
  glBindBuffer(GL_ARRAY_BUFFER, m.vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vn.size() * sizeof(float)), vn.data(),
               GL_STATIC_DRAW);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, m.ebo);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(idx.size() * sizeof(uint32_t)),
               idx.data(), GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                        reinterpret_cast<void*>(3 * sizeof(float)));
  glBindVertexArray(0);
  m.count = static_cast<int>(idx.size());
  return m;
}

bool ViewportRenderer::Init() {
  mesh_prog_ = Link(kMeshVs, kMeshFs, &error_);
  line_prog_ = Link(kLineVs, kLineFs, &error_);
  if (!mesh_prog_ || !line_prog_) return false;
  u_mvp_ = glGetUniformLocation(mesh_prog_, "u_mvp");
  u_model_ = glGetUniformLocation(mesh_prog_, "u_model");
  u_color_ = glGetUniformLocation(mesh_prog_, "u_color");
  u_eye_ = glGetUniformLocation(mesh_prog_, "u_eye");
  u_light_ = glGetUniformLocation(mesh_prog_, "u_light");
  u_flat_ = glGetUniformLocation(mesh_prog_, "u_flat");
  u_line_mvp_ = glGetUniformLocation(line_prog_, "u_mvp");
  std::vector<float> vn;
  std::vector<uint32_t> idx;
  CylinderMesh(20, vn, idx);
  cylinder_ = MakeMesh(vn, idx);
  vn.clear();
  idx.clear();
  SphereMesh(18, 10, vn, idx);
  sphere_ = MakeMesh(vn, idx);
  vn.clear();
  idx.clear();
  BoxMesh(vn, idx);
  box_ = MakeMesh(vn, idx);
  vn.clear();
  idx.clear();
  ConeMesh(12, vn, idx);
  cone_ = MakeMesh(vn, idx);
  vn.clear();
  idx.clear();
  CylinderMesh(8, vn, idx);  // arrow shafts: thin, few facets suffice
  shaft_ = MakeMesh(vn, idx);
  glGenVertexArrays(1, &line_vao_);
  glGenBuffers(1, &line_vbo_);
  glBindVertexArray(line_vao_);
  glBindBuffer(GL_ARRAY_BUFFER, line_vbo_);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 7 * sizeof(float), nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 4, GL_FLOAT, GL_FALSE, 7 * sizeof(float),
                        reinterpret_cast<void*>(3 * sizeof(float)));
  glBindVertexArray(0);
  ok_ = true;
  return true;
}

Eigen::Matrix3f WorldFromBase(const Eigen::Vector3d& gravity_base) {
  if (gravity_base.norm() < 1e-9) return Eigen::Matrix3f::Identity();
  const Eigen::Vector3f up = (-gravity_base).normalized().cast<float>();
  Eigen::Vector3f x = Eigen::Vector3f::UnitX() - up * up.x();
  if (x.norm() < 1e-3f) x = Eigen::Vector3f::UnitY() - up * up.y();
  x.normalize();
  const Eigen::Vector3f y = up.cross(x);
  Eigen::Matrix3f W;
  W.row(0) = x.transpose();
  W.row(1) = y.transpose();
  W.row(2) = up.transpose();
  return W;
}

namespace {

bool HasMesh(const std::vector<Geometry>& visuals) {
  for (const auto& g : visuals)
    if (g.kind == Geometry::Kind::kMesh) return true;
  return false;
}

// A capsule of radius r from a to b (body frame); a sphere when they coincide.
Geometry Capsule(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r,
                 const Eigen::Vector4d& rgba) {
  Geometry g;
  g.rgba = rgba;
  const Eigen::Vector3d d = b - a;
  const double len = d.norm();
  g.origin.translation() = 0.5 * (a + b);
  if (len < 1e-6) {
    g.kind = Geometry::Kind::kSphere;
    g.size << 1.15 * r, 0.0, 0.0;
    return g;
  }
  g.kind = Geometry::Kind::kCapsule;
  g.origin.linear() =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), d / len).toRotationMatrix();
  g.size << r, len, 0.0;
  return g;
}

// Radius of a link of mass m, inertia I (about its CoM) and length L along the unit axis a:
// the smaller of the solid cylinder's radius with that inertia about the axis,
// sqrt(2 a^T I a / m), and the radius of a cylinder of that mass at 1000 kg/m^3 (a hollow
// aluminium link), sqrt(m / (rho pi L)); kept within 12 .. 60 mm so that every link shows.
double LinkRadius(double m, const Eigen::Matrix3d& I, const Eigen::Vector3d& a, double L) {
  if (!(m > 0)) return 0.02;
  const double r_inertia = std::sqrt(std::max(0.0, 2.0 * a.dot(I * a) / m));
  const double r_mass = L > 1e-6 ? std::sqrt(m / (1000.0 * M_PI * L)) : r_inertia;
  return std::clamp(std::min(r_inertia, r_mass), 0.012, 0.06);
}

}  // namespace

MeshStandIns MakeMeshStandIns(const ArmModel& model) {
  MeshStandIns out;
  const int n = model.dof();
  out.bodies.resize(static_cast<size_t>(n));
  const Eigen::Vector4d link_rgba(0.78, 0.80, 0.84, 1.0), joint_rgba(0.25, 0.45, 0.75, 1.0);
  for (int i = 0; i < n; ++i) {
    const Body& b = model.bodies[static_cast<size_t>(i)];
    if (!HasMesh(b.visuals)) continue;
    Eigen::Vector3d next = Eigen::Vector3d::Zero();
    if (i + 1 < n) {
      next = model.joints[static_cast<size_t>(i) + 1].origin.translation();
    } else if (model.tip_frame >= 0 && model.tip().body == i) {
      next = model.tip().placement.translation();
    }
    const double L = next.norm();
    const Eigen::Vector3d axis = L > 1e-6 ? Eigen::Vector3d(next / L) : Eigen::Vector3d::UnitZ();
    const double r = LinkRadius(b.mass, b.inertia, axis, L);
    auto& list = out.bodies[static_cast<size_t>(i)];
    list.push_back(Capsule(Eigen::Vector3d::Zero(), next, r, link_rgba));
    // The joint: a short blue cylinder along its axis.
    Geometry j;
    j.kind = Geometry::Kind::kCylinder;
    j.rgba = joint_rgba;
    j.origin.linear() = Eigen::Quaterniond::FromTwoVectors(
                            Eigen::Vector3d::UnitZ(), model.joints[static_cast<size_t>(i)].axis)
                            .toRotationMatrix();
    j.size << 1.25 * r, 2.6 * r, 0.0;
    list.push_back(j);
    ++out.links;
  }
  if (HasMesh(model.base.visuals) && n > 0) {
    const Eigen::Vector3d p1 = model.joints[0].origin.translation();
    const Eigen::Vector3d top(0.0, 0.0, p1.z());
    const Eigen::Vector4d base_rgba(0.40, 0.42, 0.48, 1.0);
    out.base.push_back(Capsule(Eigen::Vector3d::Zero(), top, 0.07, base_rgba));
    out.base.push_back(Capsule(top, p1, 0.03, base_rgba));
    ++out.links;
  }
  return out;
}

double LowestPoint(const Geometry& g, const Eigen::Isometry3d& body_world) {
  const Eigen::Isometry3d T = body_world * g.origin;
  const Eigen::Matrix3d& R = T.linear();
  const double cz = T.translation().z(), r = g.size.x(), len = g.size.y();
  const double az = std::min(1.0, std::abs(R(2, 2)));  // the local z axis against world z
  const double across = r * std::sqrt(std::max(0.0, 1.0 - az * az));
  switch (g.kind) {
    case Geometry::Kind::kBox:
      return cz - 0.5 * (std::abs(R(2, 0)) * g.size.x() + std::abs(R(2, 1)) * g.size.y() +
                         std::abs(R(2, 2)) * g.size.z());
    case Geometry::Kind::kCylinder:
      return cz - 0.5 * len * az - across;
    case Geometry::Kind::kCapsule:
      return cz - 0.5 * len * az - r;
    case Geometry::Kind::kSphere:
      return cz - r;
    case Geometry::Kind::kMesh:
      break;
  }
  return std::numeric_limits<double>::infinity();
}

float FloorBelow(const ArmModel& model, const Eigen::Matrix3f& world_from_base) {
  const MeshStandIns stand_ins = MakeMeshStandIns(model);
  Eigen::Isometry3d world = Eigen::Isometry3d::Identity();
  world.linear() = world_from_base.cast<double>();
  double lowest = std::numeric_limits<double>::infinity();
  auto below = [&lowest](const std::vector<Geometry>& list, const Eigen::Isometry3d& at) {
    for (const Geometry& g : list) lowest = std::min(lowest, LowestPoint(g, at));
  };
  below(model.base.visuals, world);
  below(stand_ins.base, world);
  // The poses: the corners of the limits' box (up to 7 joints), then uniform samples within it
  // (a fixed seed: the same floor every start); a joint without limits turns a full turn.
  const int n = model.dof();
  Eigen::VectorXd lo = model.LowerLimits(), hi = model.UpperLimits();
  for (int j = 0; j < n; ++j) {
    if (!std::isfinite(lo[j]) || !std::isfinite(hi[j])) {
      lo[j] = -kPi;
      hi[j] = kPi;
    }
  }
  ArmData data(model);
  Eigen::VectorXd q(n);
  const int corners = n <= 7 ? 1 << n : 0;
  uint32_t seed = 12345u;
  for (int k = 0; k < corners + 3000; ++k) {
    for (int j = 0; j < n; ++j) {
      seed = seed * 1664525u + 1013904223u;  // a linear congruential generator
      const double u = k < corners ? ((k >> j) & 1) : (seed >> 8) / 16777216.0;
      q[j] = lo[j] + u * (hi[j] - lo[j]);
    }
    ForwardKinematics(model, data, q);
    for (int i = 0; i < n; ++i) {
      const Eigen::Isometry3d at = world * data.oMb[static_cast<size_t>(i)];
      below(model.bodies[static_cast<size_t>(i)].visuals, at);
      below(stand_ins.bodies[static_cast<size_t>(i)], at);
    }
  }
  if (!std::isfinite(lowest)) return -0.55f;  // nothing drawn
  return static_cast<float>(std::min(-0.55, lowest - 0.05));
}

void ViewportRenderer::SetWorld(const Eigen::Vector3d& gravity_base, float floor_z) {
  W_ = WorldFromBase(gravity_base);
  floor_z_ = floor_z;
}

void ViewportRenderer::DrawMesh(const Mesh& m, const Eigen::Matrix4f& model,
                                const Eigen::Vector4f& rgba) {
  const Eigen::Matrix4f mvp = view_proj_ * flatten_ * model;
  glUniformMatrix4fv(u_mvp_, 1, GL_FALSE, mvp.data());
  glUniformMatrix4fv(u_model_, 1, GL_FALSE, model.data());
  glUniform4fv(u_color_, 1, rgba.data());
  glBindVertexArray(m.vao);
  glDrawElements(GL_TRIANGLES, m.count, GL_UNSIGNED_INT, nullptr);
}

void ViewportRenderer::DrawGeometry(const Geometry& g, const Eigen::Isometry3d& body, float alpha,
                                    const Eigen::Vector4f* rgba) {
  const Eigen::Isometry3d T = body * g.origin;
  const Eigen::Matrix3f R = W_ * T.linear().cast<float>();
  const Eigen::Vector3f p = W_ * T.translation().cast<float>();
  Eigen::Vector4f c = rgba ? *rgba : Eigen::Vector4f(g.rgba.cast<float>());
  c[3] *= alpha;
  const float r = static_cast<float>(g.size.x()), len = static_cast<float>(g.size.y());
  switch (g.kind) {
    case Geometry::Kind::kBox:
      DrawMesh(box_, Affine(R, p, g.size.cast<float>()), c);
      break;
    case Geometry::Kind::kCylinder:
      DrawMesh(cylinder_, Affine(R, p, {r, r, len}), c);
      break;
    case Geometry::Kind::kSphere:
      DrawMesh(sphere_, Affine(R, p, {r, r, r}), c);
      break;
    case Geometry::Kind::kCapsule: {
      DrawMesh(cylinder_, Affine(R, p, {r, r, len}), c);
      const Eigen::Vector3f z = R.col(2) * (len / 2);
      DrawMesh(sphere_, Affine(R, p + z, {r, r, r}), c);
      DrawMesh(sphere_, Affine(R, p - z, {r, r, r}), c);
      break;
    }
    case Geometry::Kind::kMesh:
      break;  // mesh files are not drawn (the paper's arm has none)
  }
}

void ViewportRenderer::DrawArrow(const Eigen::Vector3f& from, const Eigen::Vector3f& vec,
                                 float radius, const Eigen::Vector4f& rgba) {
  const float L = vec.norm();
  if (L < 1e-6f) return;
  const Eigen::Vector3f d = vec / L;
  const Eigen::Matrix3f R = AlignZ(d);
  const float head = std::min(L * 0.35f, radius * 5.f);
  const float shaft = L - head;
  DrawMesh(shaft_, Affine(R, from + d * (shaft / 2), {radius, radius, shaft}), rgba);
  DrawMesh(cone_, Affine(R, from + d * shaft, {radius * 2.2f, radius * 2.2f, head}), rgba);
}

void ViewportRenderer::DrawTriad(const Eigen::Isometry3d& pose, float length, float radius,
                                 float alpha) {
  const Eigen::Vector3f o = W_ * pose.translation().cast<float>();
  const Eigen::Matrix3f R = W_ * pose.linear().cast<float>();
  const Eigen::Vector4f cols[3] = {
      {0.92f, 0.25f, 0.22f, alpha}, {0.3f, 0.82f, 0.3f, alpha}, {0.28f, 0.48f, 0.95f, alpha}};
  for (int i = 0; i < 3; ++i) DrawArrow(o, R.col(i) * length, radius, cols[i]);
}

void ViewportRenderer::DrawLines(const std::vector<float>& v, unsigned mode) {
  if (v.size() < 14) return;
  glBindVertexArray(line_vao_);
  glBindBuffer(GL_ARRAY_BUFFER, line_vbo_);
  if (v.size() > line_capacity_) {
    line_capacity_ = v.size() * 2;
    glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(line_capacity_ * sizeof(float)), nullptr,
                 GL_STREAM_DRAW);
  }
  glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(v.size() * sizeof(float)), v.data());
  glDrawArrays(mode, 0, static_cast<GLsizei>(v.size() / 7));
}

void ViewportRenderer::Render(const Scene& scene, const OrbitCamera& cam, int x, int y, int w,
                              int h) {
  if (!ok_ || w <= 0 || h <= 0) return;
  glViewport(x, y, w, h);
  glEnable(GL_SCISSOR_TEST);
  glScissor(x, y, w, h);
  glClearColor(0.155f, 0.165f, 0.185f, 1.f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glDisable(GL_SCISSOR_TEST);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  glDisable(GL_CULL_FACE);
  view_proj_ = cam.Projection(static_cast<float>(w) / static_cast<float>(h)) * cam.View();
  eye_ = cam.Eye();
  if (scene.model) {
    const ArmModel& m = *scene.model;
    if (stand_in_model_ != &m || stand_in_source_ != m.source ||
        stand_ins_.bodies.size() != m.bodies.size()) {
      stand_ins_ = MakeMeshStandIns(m);
      stand_in_model_ = &m;
      stand_in_source_ = m.source;
    }
  }

  // Lines first (grid, path, trace): world coordinates.
  glUseProgram(line_prog_);
  glUniformMatrix4fv(u_line_mvp_, 1, GL_FALSE, view_proj_.data());
  std::vector<float>& v = scratch_;
  auto vert = [&v](const Eigen::Vector3f& p, float r, float g, float b, float a) {
    v.insert(v.end(), {p.x(), p.y(), p.z(), r, g, b, a});
  };
  if (scene.show_grid) {
    // Floor plate: flat colour through the line shader (cheap fragments on a software GL).
    v.clear();
    const float hp = 1.5f, fz = floor_z_ - 0.002f;
    for (const auto& c : {Eigen::Vector3f(-hp, -hp, fz), Eigen::Vector3f(hp, -hp, fz),
                          Eigen::Vector3f(-hp, hp, fz), Eigen::Vector3f(hp, hp, fz)}) {
      vert(c, 0.115f, 0.12f, 0.135f, 1.f);
    }
    glDisable(GL_BLEND);
    DrawLines(v, GL_TRIANGLE_STRIP);
    glEnable(GL_BLEND);
    v.clear();
    const float half = 1.5f, step = 0.1f;
    const int n = static_cast<int>(std::lround(half / step));
    for (int i = -n; i <= n; ++i) {
      const float s = i * step, a = (i % 5 == 0) ? 0.22f : 0.10f;
      vert({s, -half, floor_z_}, 0.8f, 0.82f, 0.86f, a);
      vert({s, half, floor_z_}, 0.8f, 0.82f, 0.86f, a);
      vert({-half, s, floor_z_}, 0.8f, 0.82f, 0.86f, a);
      vert({half, s, floor_z_}, 0.8f, 0.82f, 0.86f, a);
    }
    glDepthMask(GL_FALSE);
    DrawLines(v, GL_LINES);
    glDepthMask(GL_TRUE);
    DrawShadows(scene);
  }
  glLineWidth(2.0f);
  if (scene.show_path && scene.path_d && scene.path_d->size() >= 2) {
    v.clear();
    for (const auto& p : *scene.path_d) vert(W_ * p.cast<float>(), 0.35f, 0.75f, 1.0f, 0.85f);
    DrawLines(v, GL_LINE_STRIP);
  }
  if (scene.show_trace && scene.trace && scene.trace->size() >= 2) {
    v.clear();
    const size_t n = scene.trace->size();
    for (size_t i = 0; i < n; ++i) {
      const float a = 0.15f + 0.85f * static_cast<float>(i) / static_cast<float>(n - 1);
      vert(W_ * (*scene.trace)[i].cast<float>(), 1.0f, 0.72f, 0.2f, a);
    }
    DrawLines(v, GL_LINE_STRIP);
  }
  glLineWidth(1.0f);

  glDisable(GL_BLEND);  // opaque pass: blending costs per pixel on a software rasterizer
  glUseProgram(mesh_prog_);
  glUniform3fv(u_eye_, 1, eye_.data());
  const Eigen::Vector3f light(0.45f, 0.3f, 0.85f);
  glUniform3fv(u_light_, 1, light.data());
  if (scene.model) {
    const ArmModel& m = *scene.model;
    for (const auto& g : m.base.visuals) DrawGeometry(g, Eigen::Isometry3d::Identity(), 1.f);
    for (const auto& g : stand_ins_.base) DrawGeometry(g, Eigen::Isometry3d::Identity(), 1.f);
    if (scene.body_poses) {
      for (size_t i = 0; i < m.bodies.size() && i < scene.body_poses->size(); ++i) {
        for (const auto& g : m.bodies[i].visuals) DrawGeometry(g, (*scene.body_poses)[i], 1.f);
        for (const auto& g : stand_ins_.bodies[i]) DrawGeometry(g, (*scene.body_poses)[i], 1.f);
      }
      if (scene.show_body_frames) {
        for (const auto& T : *scene.body_poses) DrawTriad(T, 0.05f, 0.0025f, 0.8f);
      }
    }
  }
  if (scene.show_base) DrawTriad(Eigen::Isometry3d::Identity(), 0.12f, 0.004f, 1.f);
  if (scene.show_ee) DrawTriad(scene.ee, 0.07f, 0.003f, 1.f);
  for (const auto& a : scene.arrows) {
    DrawArrow(W_ * a.origin.cast<float>(), W_ * (a.vector * scene.force_scale).cast<float>(),
              0.005f, a.rgba);
  }
  DrawTranslucent(scene);
  glBindVertexArray(0);
  glUseProgram(0);
  glDisable(GL_DEPTH_TEST);
}

// The arm's and the ghost arm's shadows on the floor, straight down (world -z), opaque and unlit:
// where each stands over the floor, and how high (the ghost's in a dim orange, a little above the
// arm's so that the two never fight for a pixel).
void ViewportRenderer::DrawShadows(const Scene& scene) {
  if (!scene.model) return;
  const ArmModel& m = *scene.model;
  glDisable(GL_BLEND);
  glUseProgram(mesh_prog_);
  glUniform1f(u_flat_, 1.f);
  auto cast = [&](const std::vector<Eigen::Isometry3d>* poses, float lift,
                  const Eigen::Vector4f& rgba) {
    if (!poses) return;
    flatten_ = Eigen::Matrix4f::Identity();
    flatten_(2, 2) = 0.f;
    flatten_(2, 3) = floor_z_ + lift;
    for (size_t i = 0; i < m.bodies.size() && i < poses->size(); ++i) {
      for (const auto& g : m.bodies[i].visuals) DrawGeometry(g, (*poses)[i], 1.f, &rgba);
      for (const auto& g : stand_ins_.bodies[i]) DrawGeometry(g, (*poses)[i], 1.f, &rgba);
    }
  };
  cast(scene.body_poses, 0.001f, scene.shadow_rgba);
  cast(scene.ghost_poses, 0.002f, scene.ghost_shadow_rgba);
  flatten_ = Eigen::Matrix4f::Identity();
  glUniform1f(u_flat_, 0.f);
  glUseProgram(line_prog_);
  glEnable(GL_BLEND);
}

// Translucent last: the target triad and the ghost arm of the measured joints, in the link
// panel's "measured" orange (not the arm's grey: it reads as another arm, not a copy of this
// one standing in the floor), depth-tested against the floor plate and the arm.
void ViewportRenderer::DrawTranslucent(const Scene& scene) {
  glEnable(GL_BLEND);
  glDepthMask(GL_FALSE);
  if (scene.show_target) {
    DrawTriad(scene.target, 0.09f, 0.0022f, 0.45f);
    DrawMesh(sphere_,
             Affine(Eigen::Matrix3f::Identity(), W_ * scene.target.translation().cast<float>(),
                    {0.008f, 0.008f, 0.008f}),
             {0.35f, 0.75f, 1.0f, 0.6f});
  }
  if (scene.model && scene.ghost_poses) {
    const ArmModel& m = *scene.model;
    for (size_t i = 0; i < m.bodies.size() && i < scene.ghost_poses->size(); ++i) {
      for (const auto& g : m.bodies[i].visuals)
        DrawGeometry(g, (*scene.ghost_poses)[i], 1.f, &scene.ghost_rgba);
      if (i < stand_ins_.bodies.size()) {
        for (const auto& g : stand_ins_.bodies[i])
          DrawGeometry(g, (*scene.ghost_poses)[i], 1.f, &scene.ghost_rgba);
      }
    }
  }
  glDepthMask(GL_TRUE);
}

}  // namespace armlab::ui

// URDF -> ArmModel through urdfdom. TinyXML is used first only to report XML errors with
// their line and column (urdfdom reports them without a position).
#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <sstream>
#include <unordered_map>
#include <unordered_set>

#include "engine/model/input_file.h"
#include "engine/model/model.h"
#include "engine/model/urdf_checks.h"

namespace armlab {
namespace {

// Collects urdfdom's console_bridge messages while parsing, so errors reach the exception.
class CaptureHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      if (!messages.empty()) messages += "; ";
      messages += text;
    }
  }
  std::string messages;
};

std::mutex g_parse_mutex;  // console_bridge's output handler is process-global

Eigen::Isometry3d ToIsometry(const urdf::Pose& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  T.translation() << p.position.x, p.position.y, p.position.z;
  return T;
}

struct Loader {
  std::string file;
  ArmModel model;

  [[noreturn]] void Fail(const std::string& what) const { throw ModelError(file + ": " + what); }

  // Adds link's inertial (placed at T in body frame) to `body`, after validating it.
  void AddInertial(Body& body, const urdf::Link& link, const Eigen::Isometry3d& T) const {
    if (!link.inertial) return;
    const urdf::Inertial& in = *link.inertial;
    if (!(in.mass > 0.0)) {
      Fail("link '" + link.name + "': <inertial><mass value=\"" + std::to_string(in.mass) +
           "\"> is not positive");
    }
    Eigen::Matrix3d I;
    I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(I);
    if (!I.allFinite() || eig.eigenvalues().minCoeff() <= 0.0) {
      std::ostringstream os;
      os << "link '" << link.name << "': <inertial><inertia> is not positive definite "
         << "(eigenvalues " << eig.eigenvalues().transpose() << ")";
      Fail(os.str());
    }
    const Eigen::Isometry3d Tc = T * ToIsometry(in.origin);
    const Eigen::Matrix3d Ib = Tc.linear() * I * Tc.linear().transpose();
    const Eigen::Vector3d c = Tc.translation();
    // Combine two rigid bodies about their common centre of mass (parallel axis theorem).
    const double m_new = body.mass + in.mass;
    const Eigen::Vector3d com_new = (body.mass * body.com + in.mass * c) / m_new;
    auto shift = [](double m, const Eigen::Vector3d& d) {
      return m * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
    };
    body.inertia =
        body.inertia + shift(body.mass, body.com - com_new) + Ib + shift(in.mass, c - com_new);
    body.com = com_new;
    body.mass = m_new;
  }

  void AddVisuals(Body& body, const urdf::Link& link, const Eigen::Isometry3d& T) const {
    for (const auto& vis : link.visual_array) {
      if (!vis || !vis->geometry) continue;
      Geometry g;
      g.origin = T * ToIsometry(vis->origin);
      g.source_link = link.name;
      switch (vis->geometry->type) {
        case urdf::Geometry::BOX: {
          const auto& b = static_cast<const urdf::Box&>(*vis->geometry);
          g.kind = Geometry::Kind::kBox;
          g.size << b.dim.x, b.dim.y, b.dim.z;
          break;
        }
        case urdf::Geometry::CYLINDER: {
          const auto& c = static_cast<const urdf::Cylinder&>(*vis->geometry);
          g.kind = Geometry::Kind::kCylinder;
          g.size << c.radius, c.length, 0.0;
          break;
        }
        case urdf::Geometry::SPHERE: {
          const auto& s = static_cast<const urdf::Sphere&>(*vis->geometry);
          g.kind = Geometry::Kind::kSphere;
          g.size << s.radius, 0.0, 0.0;
          break;
        }
        case urdf::Geometry::MESH: {
          const auto& m = static_cast<const urdf::Mesh&>(*vis->geometry);
          g.kind = Geometry::Kind::kMesh;
          g.mesh = m.filename;
          g.size << m.scale.x, m.scale.y, m.scale.z;
          break;
        }
      }
      if (vis->material) {
        const auto& c = vis->material->color;
        g.rgba << c.r, c.g, c.b, c.a;
      }
      body.visuals.push_back(g);
    }
  }

  // Adds a link rigidly to body index k (-1: base) at placement T, with everything below it
  // except the child `skip` (the next link on the chain). An explicit stack, not recursion: a
  // deep URDF must not overflow the C++ stack.
  void AddRigid(int k, const urdf::Link& top, const Eigen::Isometry3d& T_top,
                const urdf::Link* skip) {
    Body& body = k < 0 ? model.base : model.bodies[static_cast<size_t>(k)];
    std::vector<std::pair<const urdf::Link*, Eigen::Isometry3d>> stack{{&top, T_top}};
    while (!stack.empty()) {
      const urdf::Link& link = *stack.back().first;
      const Eigen::Isometry3d T = stack.back().second;
      stack.pop_back();
      if (k >= 0) AddInertial(body, link, T);
      AddVisuals(body, link, T);
      model.frames.push_back(Frame{link.name, k, T});
      // Children in reverse so that they come off the stack in the URDF's order.
      for (auto it = link.child_links.rbegin(); it != link.child_links.rend(); ++it) {
        const auto& child = *it;
        if (!child || child.get() == skip) continue;
        const urdf::Joint& j = *child->parent_joint;
        // Off-chain subtrees are lumped rigidly at their zero pose.
        stack.emplace_back(child.get(), T * ToIsometry(j.parent_to_joint_origin_transform));
      }
      skip = nullptr;  // only among the children of `top`
    }
  }

  // The leaf below `top` reached over the most movable joints (ties: the smallest name), by
  // an iterative post-order walk.
  static std::string DeepestLeaf(const urdf::Link& top) {
    struct Best {
      int depth = 0;
      std::string leaf;
    };
    std::unordered_map<const urdf::Link*, Best> best;
    std::vector<std::pair<const urdf::Link*, bool>> stack{{&top, false}};
    while (!stack.empty()) {
      auto [link, expanded] = stack.back();
      stack.pop_back();
      if (!expanded) {
        stack.emplace_back(link, true);
        for (const auto& child : link->child_links) stack.emplace_back(child.get(), false);
        continue;
      }
      Best b{-1, {}};
      for (const auto& child : link->child_links) {
        Best& c = best[child.get()];
        const int d = c.depth + (child->parent_joint->type == urdf::Joint::FIXED ? 0 : 1);
        if (d > b.depth || (d == b.depth && c.leaf < b.leaf)) b = Best{d, std::move(c.leaf)};
        best.erase(child.get());
      }
      if (b.depth < 0) b = Best{0, link->name};
      best[link] = std::move(b);
    }
    return best[&top].leaf;
  }

  // The links must form a tree: every link the child of at most one joint, every link reached
  // from the root. Otherwise a kinematic loop, named by its joints.
  void CheckTree(const urdf::ModelInterface& urdf) const {
    std::unordered_map<std::string, std::string> parent_joint;  // child link -> joint
    for (const auto& [name, joint] : urdf.joints_) {
      if (!joint) continue;
      auto [it, fresh] = parent_joint.emplace(joint->child_link_name, name);
      if (!fresh) {
        Fail("link '" + joint->child_link_name + "' is the child of two joints, '" + it->second +
             "' and '" + name + "' (a kinematic loop; armlab needs a tree)");
      }
    }
    std::unordered_set<const urdf::Link*> reached;
    std::vector<const urdf::Link*> stack{urdf.getRoot().get()};
    while (!stack.empty()) {
      const urdf::Link* l = stack.back();
      stack.pop_back();
      if (!reached.insert(l).second) Fail("link '" + l->name + "' is reached twice (a loop)");
      for (const auto& c : l->child_links) stack.push_back(c.get());
    }
    for (const auto& [name, link] : urdf.links_) {
      if (reached.count(link.get())) continue;
      // Not below the root: follow the parents until a link repeats; that is the loop.
      std::vector<std::string> joints;
      std::unordered_set<std::string> seen;
      std::string cur = name;
      while (seen.insert(cur).second && parent_joint.count(cur)) {
        const std::string& j = parent_joint[cur];
        joints.push_back(j);
        cur = urdf.joints_.at(j)->parent_link_name;
      }
      std::string list;
      for (const auto& j : joints) list += (list.empty() ? "'" : ", '") + j + "'";
      Fail("kinematic loop: link '" + name + "' is not below the root link '" +
           urdf.getRoot()->name + "'" + (list.empty() ? "" : " (joints " + list + ")") +
           "; armlab needs a tree");
    }
  }

  // A link of the file by name (the chain's base or tip), or a failure that names some links.
  urdf::LinkConstSharedPtr FindLink(const urdf::ModelInterface& urdf, const std::string& name,
                                    const char* role) const {
    urdf::LinkConstSharedPtr l = urdf.getLink(name);
    if (!l) {
      std::vector<std::string> names;
      for (const auto& kv : urdf.links_) names.push_back(kv.first);
      std::string some;
      for (size_t i = 0; i < names.size() && i < 12; ++i) some += (i ? ", " : "") + names[i];
      if (names.size() > 12) some += ", ...";
      Fail(std::string("unknown ") + role + " link '" + name + "' (links: " + some + ")");
    }
    return l;
  }

  // The links from base to tip (the tip must be below the base).
  std::vector<urdf::LinkConstSharedPtr> ChainPath(const urdf::LinkConstSharedPtr& base,
                                                  const urdf::LinkConstSharedPtr& tip) const {
    std::vector<urdf::LinkConstSharedPtr> path;  // tip .. base
    for (urdf::LinkConstSharedPtr l = tip; l; l = l->getParent()) {
      path.push_back(l);
      if (l == base) break;
    }
    if (path.back() != base) {
      Fail("no chain from base link '" + base->name + "' to tip link '" + tip->name +
           "': the tip is not below the base");
    }
    std::reverse(path.begin(), path.end());
    return path;
  }

  // <limit>: velocity and effort (0 or less is not "unlimited", as the simulation would take
  // it: refused), the position range of a joint that is not continuous.
  void ReadLimits(const urdf::Joint& j, Joint& joint) const {
    if (!j.limits) return;
    for (const auto& [attr, v] : {std::pair<const char*, double>{"velocity", j.limits->velocity},
                                  {"effort", j.limits->effort}}) {
      if (!(v > 0)) {
        std::ostringstream os;
        os << "joint '" << j.name << "': <limit " << attr << "=\"" << v
           << "\">: must be positive (a movable joint in the chain needs its real limit; "
           << "make it fixed if it does not move)";
        Fail(os.str());
      }
    }
    joint.limits.velocity = j.limits->velocity;
    joint.limits.effort = j.limits->effort;
    if (joint.type != JointType::kContinuous) {
      joint.limits.has_position = true;
      joint.limits.lower = j.limits->lower;
      joint.limits.upper = j.limits->upper;
      if (joint.limits.lower > joint.limits.upper) {
        Fail("joint '" + j.name + "': <limit> lower > upper");
      }
    }
  }

  // A movable joint of the chain `chain` (base -> tip, for the messages), its origin in the
  // previous body's frame.
  Joint MakeJoint(const urdf::Joint& j, const Eigen::Isometry3d& origin,
                  const std::string& chain) const {
    if (j.mimic) {
      Fail("joint '" + j.name + "' inside the chain " + chain + " is a <mimic> joint of '" +
           j.mimic->joint_name +
           "' (not supported in a serial chain; choose the chain with base and tip)");
    }
    Joint joint;
    joint.name = j.name;
    switch (j.type) {
      case urdf::Joint::REVOLUTE:
        joint.type = JointType::kRevolute;
        break;
      case urdf::Joint::CONTINUOUS:
        joint.type = JointType::kContinuous;
        break;
      case urdf::Joint::PRISMATIC:
        joint.type = JointType::kPrismatic;
        break;
      default:
        Fail("joint '" + j.name + "' has an unsupported type (floating or planar)");
    }
    joint.origin = origin;
    Eigen::Vector3d axis(j.axis.x, j.axis.y, j.axis.z);
    if (!axis.allFinite()) Fail("joint '" + j.name + "': <axis> is not finite");
    // Scaled before normalising: the norm of (1e200, 1e200, 0) overflows.
    const double big = axis.cwiseAbs().maxCoeff();
    if (!(big > 1e-12)) Fail("joint '" + j.name + "': <axis> is zero");
    if (big > 1e6) {
      Fail("joint '" + j.name + "': <axis> has a component beyond 1e6 (give a unit " +
           "direction such as \"0 0 1\")");
    }
    joint.axis = (axis / big).normalized();
    ReadLimits(j, joint);
    return joint;
  }

  // Mimic joints elsewhere in the file do not move this chain: ignored, with one note.
  void NoteMimicsOutside(const urdf::ModelInterface& urdf) {
    std::string mimics;
    for (const auto& [name, joint] : urdf.joints_) {
      if (joint && joint->mimic && model.JointIndex(name) < 0) {
        mimics += (mimics.empty() ? "" : ", ") + name;
      }
    }
    if (!mimics.empty()) {
      model.notes.push_back("<mimic> joints outside the chain " + model.base_link + " -> " +
                            model.tip_link + " ignored: " + mimics);
    }
  }

  void Build(const urdf::ModelInterface& urdf, const LoadOptions& opt) {
    model.source = file;
    urdf::LinkConstSharedPtr root = urdf.getRoot();
    if (!root) Fail("the URDF has no root link");
    CheckTree(urdf);
    const urdf::LinkConstSharedPtr base =
        opt.base_link.empty() ? root : FindLink(urdf, opt.base_link, "base");
    std::string tip_name = opt.tip_link;
    if (tip_name.empty()) tip_name = DeepestLeaf(*base);
    const urdf::LinkConstSharedPtr tip = FindLink(urdf, tip_name, "tip");
    const std::vector<urdf::LinkConstSharedPtr> path = ChainPath(base, tip);
    model.base_link = base->name;
    model.tip_link = tip->name;
    model.base.name = base->name;

    int k = -1;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();  // link frame in body k's frame
    for (size_t i = 0; i < path.size(); ++i) {
      if (i > 0) {
        const urdf::Joint& j = *path[i]->parent_joint;
        const Eigen::Isometry3d origin = ToIsometry(j.parent_to_joint_origin_transform);
        if (j.type == urdf::Joint::FIXED) {
          T = T * origin;
        } else {
          model.joints.push_back(MakeJoint(j, T * origin, base->name + " -> " + tip->name));
          Body body;
          body.name = path[i]->name;
          model.bodies.push_back(body);
          ++k;
          T = Eigen::Isometry3d::Identity();
        }
      }
      const urdf::Link* next = i + 1 < path.size() ? path[i + 1].get() : nullptr;
      AddRigid(k, *path[i], T, next);
    }
    if (model.joints.empty()) {
      Fail("no movable joint between base link '" + base->name + "' and tip link '" + tip->name +
           "'");
    }
    model.tip_frame = model.FrameIndex(tip->name);
    NoteMimicsOutside(urdf);
  }
};

// Every number of a loaded model finite and physically plausible (lengths within 1 km, masses
// within 1e6 kg), so that kinematics and dynamics cannot overflow: an origin of 1e308 m passes
// urdfdom but gives M(q) = NaN.
void CheckFinite(const ArmModel& m, const std::string& file) {
  auto fail = [&](const std::string& what) { throw ModelError(file + ": " + what); };
  auto check_pose = [&](const Eigen::Isometry3d& T, const std::string& what) {
    if (!T.matrix().allFinite() || T.translation().cwiseAbs().maxCoeff() > 1e3)
      fail(what + ": origin not finite or beyond 1000 m");
  };
  for (const Joint& j : m.joints) {
    check_pose(j.origin, "joint '" + j.name + "'");
    if (!j.axis.allFinite()) fail("joint '" + j.name + "': <axis> not finite");
    const JointLimits& l = j.limits;
    if (std::isnan(l.lower) || std::isnan(l.upper) || std::isnan(l.velocity) ||
        std::isnan(l.effort) ||
        (l.has_position && !(std::isfinite(l.lower) && std::isfinite(l.upper))))
      fail("joint '" + j.name + "': <limit> not finite");
  }
  for (const Body& b : m.bodies) {
    if (!std::isfinite(b.mass) || b.mass > 1e6 || !b.com.allFinite() ||
        b.com.cwiseAbs().maxCoeff() > 1e3 || !b.inertia.allFinite() ||
        b.inertia.cwiseAbs().maxCoeff() > 1e9)
      fail("link '" + b.name +
           "': mass, centre of mass or inertia not finite or beyond 1e6 kg, "
           "1000 m, 1e9 kg m^2");
  }
  for (const Frame& f : m.frames) check_pose(f.placement, "link '" + f.name + "'");
  if (!m.gravity.allFinite()) fail("<gravity> not finite");
}

}  // namespace

ArmModel LoadUrdfString(const std::string& xml, const std::string& name, const LoadOptions& opt) {
  CheckXmlDepth(xml, name, kMaxUrdfXmlDepth);  // TinyXML recurses once per level
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  if (doc.Error()) {
    throw ModelError(name + ":" + std::to_string(doc.ErrorRow()) + ":" +
                     std::to_string(doc.ErrorCol()) + ": XML error: " + doc.ErrorDesc());
  }
  CheckUrdfNumbers(doc, name);  // urdfdom reads "abc" as 0
  urdf::ModelInterfaceSharedPtr urdf;
  std::string messages;
  {
    std::lock_guard<std::mutex> lock(g_parse_mutex);
    CaptureHandler capture;
    console_bridge::useOutputHandler(&capture);
    urdf = urdf::parseURDF(xml);
    console_bridge::restorePreviousOutputHandler();
    messages = capture.messages;
  }
  if (!urdf) {
    throw ModelError(name + ": not a valid URDF" + (messages.empty() ? "" : ": " + messages));
  }
  // urdfdom's links own their children through shared_ptr: destroying a deep chain recurses
  // once per link. Drop the child pointers first (the model's map still owns every link).
  struct Unlink {
    urdf::ModelInterface* m;
    ~Unlink() {
      for (auto& kv : m->links_) {
        if (!kv.second) continue;
        kv.second->child_links.clear();
        kv.second->child_joints.clear();
      }
    }
  } unlink{urdf.get()};
  Loader loader{name, {}};
  loader.Build(*urdf, opt);
  loader.model.robot = urdf->getName();
  // armlab's own <gravity xyz="..."/> under <robot> (ignored by other URDF tools).
  if (const TiXmlElement* g = doc.RootElement()->FirstChildElement("gravity")) {
    const char* xyz = g->Attribute("xyz");
    std::istringstream is(xyz ? xyz : "");
    Eigen::Vector3d v;
    if (!(is >> v.x() >> v.y() >> v.z()) || !v.allFinite()) {
      throw ModelError(name + ":" + std::to_string(g->Row()) +
                       ": <gravity xyz=\"...\"> needs three numbers");
    }
    loader.model.gravity = v;
  }
  CheckFinite(loader.model, name);
  return loader.model;
}

ArmModel LoadUrdf(const std::string& path, const LoadOptions& options) {
  std::string xml = ReadInputFile(path, kUrdfFile);
  // The last model loaded, by its file's bytes, path and options: one arm is loaded several
  // times per run (the scenario's checks, the session's true model) and once more per point of
  // a study in the same worker process, and parsing is most of it (~0.3 ms for the R7). Only a
  // model that loaded is kept; the file is read every time, so a changed file is parsed again.
  struct Last {
    std::string xml, path, base, tip;
    ArmModel model;
    bool valid = false;
  };
  static std::mutex mutex;
  static Last last;
  {
    std::lock_guard<std::mutex> lock(mutex);
    if (last.valid && last.xml == xml && last.path == path && last.base == options.base_link &&
        last.tip == options.tip_link) {
      return last.model;
    }
  }
  ArmModel model = LoadUrdfString(xml, path, options);
  std::lock_guard<std::mutex> lock(mutex);
  last = Last{std::move(xml), path, options.base_link, options.tip_link, model, true};
  return model;
}

}  // namespace armlab

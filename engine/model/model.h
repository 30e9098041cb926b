// The arm as constant data (MuJoCo mjModel / Pinocchio Model): loaded once from URDF, never
// changed by algorithms. Working memory lives in ArmData (dynamics.h).
#pragma once

#include <Eigen/Geometry>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace armlab {

// Thrown while loading or configuring. The message names the file and the element.
class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class JointType { kRevolute, kContinuous, kPrismatic };

struct JointLimits {
  bool has_position = false;  // false for continuous joints
  double lower = -std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  double velocity = std::numeric_limits<double>::infinity();  // rad/s or m/s
  double effort = std::numeric_limits<double>::infinity();    // N m or N
};

// Drawing geometry, in the frame of the body it is attached to.
struct Geometry {
  enum class Kind { kBox, kCylinder, kSphere, kCapsule, kMesh };
  Kind kind = Kind::kBox;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  // box: x y z; cylinder/capsule: radius,
                                                   // length, 0 (along local z); sphere: r
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
  Eigen::Vector4d rgba{0.7, 0.7, 0.75, 1.0};
  std::string mesh;         // file name for kMesh (not drawn; kept for information)
  std::string source_link;  // URDF link it came from (after merging fixed joints)
};

// A rigid body of the chain. Its frame is the frame of the joint that moves it.
struct Body {
  std::string name;  // URDF link name (the first link of a group merged over fixed joints)
  double mass = 0.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();      // in the body frame
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // about the CoM, body-frame axes
  std::vector<Geometry> visuals;
};

struct Joint {
  std::string name;
  JointType type = JointType::kRevolute;
  // Pose of this joint's frame in the previous body's frame (or the base frame), at q = 0.
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // unit vector, joint frame
  JointLimits limits;
};

// Extra named frame rigidly attached to a body (tool frames, fixed links of the URDF).
struct Frame {
  std::string name;
  int body = -1;                                                // -1: the base
  Eigen::Isometry3d placement = Eigen::Isometry3d::Identity();  // in that body's frame
};

struct ArmModel {
  std::string source;  // file the model was loaded from
  std::string robot;   // the URDF's <robot name="...">
  std::string base_link;
  std::string tip_link;
  std::vector<Joint> joints;  // n movable joints, base to tip
  std::vector<Body> bodies;   // n bodies; bodies[i] moves with joints[i]
  Body base;                  // the fixed base (drawn only; inertia unused)
  std::vector<Frame> frames;  // every fixed link merged into a body, the tip among them
  int tip_frame = -1;         // index into frames of the tip link
  // Gravitational acceleration in the base frame (m/s^2): (0, 0, -9.81) unless the URDF has
  // armlab's <gravity xyz="..."/> element under <robot> (the paper asset carries the gravity
  // derived from the fit to the real robot, see r7_mapping.h).
  Eigen::Vector3d gravity{0.0, 0.0, -9.81};
  // What the loader ignored or assumed, for the user (e.g. mimic joints outside the chain).
  std::vector<std::string> notes;

  int dof() const { return static_cast<int>(joints.size()); }
  // Tip frame placement in the last body's frame.
  const Frame& tip() const { return frames.at(static_cast<size_t>(tip_frame)); }
  int FrameIndex(const std::string& name) const;  // -1 when absent
  int JointIndex(const std::string& name) const;  // -1 when absent
  Eigen::VectorXd LowerLimits() const;            // -inf where none
  Eigen::VectorXd UpperLimits() const;            // +inf where none
  Eigen::VectorXd VelocityLimits() const;         // +inf where none
  Eigen::VectorXd EffortLimits() const;           // +inf where none
};

struct LoadOptions {
  std::string base_link;  // empty: the URDF's root link
  std::string tip_link;   // empty: the leaf reached over the most movable joints from base
};

// Loads the serial chain base_link -> tip_link of a URDF file through urdfdom. Fixed joints are
// merged into the body before them (inertia, visuals, frames). Links hanging off the chain that
// are not on it are lumped rigidly (at their zero pose) into the chain body they hang from.
// Throws ModelError naming the file and element on: missing file, XML error, unknown link,
// no chain between the links, mimic joint inside the chain (mimic joints elsewhere are
// ignored and listed in notes), non-positive mass, inertia that is
// not positive definite, zero joint axis.
ArmModel LoadUrdf(const std::string& path, const LoadOptions& options = {});
ArmModel LoadUrdfString(const std::string& xml, const std::string& name_for_errors,
                        const LoadOptions& options = {});

// The nominal model of a controller under "model uncertainty": every mass and inertia scaled
// by factor (e.g. 1.5 for the paper's M = M + 0.5 M). M, C and G are linear in the inertial
// parameters, so each of them is scaled by exactly factor.
ArmModel ScaleInertia(const ArmModel& model, double factor);

}  // namespace armlab

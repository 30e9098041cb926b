// The real arm's own model on the link: whether a model is the real 7-joint right arm, a
// sampled trajectory of its joints (what a simulated real arm followed), and the gap between
// the simulated and the measured arm. Used by `armlab link` and the GUI's link loop alike.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "engine/link/link_session.h"
#include "engine/link/real_limits.h"
#include "engine/model/dynamics.h"
#include "engine/model/model.h"

namespace armlab::link {

// True when the model's joints are r_shoulder_p_joint .. r_wrist_r_joint in the link's order
// (assets/r7f_right_arm.urdf, or noid.urdf with base body_link).
bool IsRealArm(const ArmModel& model);

// Real joints sampled every dt from t = 0, linearly interpolated; over after the last sample.
struct RealJointPath {
  double dt = 0.001;
  std::shared_ptr<const std::vector<RealJoints>> q;

  double duration() const;
  bool Sample(double t, RealJoints* out) const;  // allocation free
  RealTrajectory AsFunction() const;             // shares q (immutable)
};

// Tip position (FK of the real model) at real joints q.
Eigen::Vector3d RealTip(const ArmModel& model, ArmData& data, const RealJoints& q);

// The gap simulated - measured over the ticks that got a fresh reply to a motion command while
// executing. A reply reports the pose reached under the previous command, so the gap is taken
// against the simulated joints one tick earlier; tip_rms_same_tick_m is the same-tick figure.
struct RealGap {
  int ticks = 0;
  RealJoints rms{}, max{};  // rad, per joint
  double tip_rms_m = 0.0, tip_max_m = 0.0, tip_rms_same_tick_m = 0.0;
};

// Accumulates RealGap sample by sample (the GUI adds them as they are drained).
class RealGapAccumulator {
 public:
  explicit RealGapAccumulator(std::shared_ptr<const ArmModel> model);
  void Reset();
  // The next link sample, in tick order.
  void Add(const LinkSample& s);
  RealGap gap() const;
  // Tip of q on the model (for views of the same samples).
  Eigen::Vector3d Tip(const RealJoints& q);

 private:
  std::shared_ptr<const ArmModel> model_;
  ArmData data_;
  bool have_prev_ = false;
  LinkSample prev_;
  int n_ = 0;
  RealJoints sq_{}, max_{};
  double sq_tip_ = 0.0, max_tip_ = 0.0, sq_tip0_ = 0.0;
};

RealGap ComputeRealGap(std::shared_ptr<const ArmModel> model,
                       const std::vector<LinkSample>& samples);

}  // namespace armlab::link

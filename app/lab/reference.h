// The reference: the desired joint trajectory q_d, qd_d, qdd_d and tip poses at every control
// tick, built once by IK before a run (reference.cpp) and shared read-only between the sessions
// that run it; and its files (reference_file.cpp) for studies in other processes.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/lab/scenario.h"
#include "engine/model/model.h"

namespace armlab::sim {

// The desired joint trajectory at every control tick, computed once before running
// (warm-started IK along the Cartesian path; see reference.cpp).
struct Reference {
  double dt = 0.001;
  std::vector<double> t;                    // tick times, t[k] = k dt
  std::vector<Eigen::VectorXd> q, qd, qdd;  // q_d(t_k) and its derivatives
  std::vector<Eigen::Vector3d> p;           // desired tip position (FK of q_d), base frame
  std::vector<Eigen::Quaterniond> R;        // desired tip orientation
  // IK along the path (Cartesian trajectories): worst residuals, total iterations, time.
  double ik_max_position_error_m = 0.0;
  double ik_max_rotation_error_rad = 0.0;
  long ik_iterations = 0;
  double ik_time_s = 0.0;
  double outside_limits_rad = 0.0;  // how far q_d leaves the model's joint limits (0: inside)
  // The run's length in ticks. The arrays may hold fewer samples (stored()): a path that ends
  // before the run (joint waypoints after the last one, Cartesian waypoints, a path the IK
  // ended early) holds its last sample, which is kept once instead of once per tick, so that a
  // long run's reference does not grow with its duration (0: every tick is stored).
  size_t ticks = 0;
  size_t size() const { return ticks ? ticks : t.size(); }
  size_t stored() const { return t.size(); }
  // The array index of tick k (k clamped to the stored samples: the held tail).
  size_t Sample(size_t k) const { return t.empty() ? 0 : std::min(k, t.size() - 1); }
  // Index of the tick at time t (clamped; wraps when the trajectory loops).
  size_t Index(double time, bool loop) const;
};
// The build stopped because *stop became true (a signal): not bad input, not a result; the
// command writes what exists, marked interrupted. what(): where the build was.
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
// *stop (when given) is checked at every IK sample: Interrupted within one sample of it. A
// path the IK cannot follow stops at its first unreachable sample (the error names it).
Reference BuildReference(const Scenario& scenario, const ArmModel& model,
                         const std::atomic<bool>* stop = nullptr);
// The reference a Session of this scenario builds (its URDF and gravity), to share between
// sessions that differ only in controller, gains, disturbances or model uncertainty.
std::shared_ptr<const Reference> BuildSharedReference(const Scenario& scenario,
                                                      const std::atomic<bool>* stop = nullptr);
// A reference on disk (app/lab/reference_file.cpp), for runs in separate processes that
// share a trajectory (armlab sweep's points; `armlab run --reference`). ReferenceKey: every
// input BuildReference reads (the URDF's path and a digest of its contents, base, tip,
// gravity, trajectory, IK settings, rate, duration) as canonical text; two scenarios with the
// same key build bit-identical references. The file holds the key, then the arrays as this
// machine's doubles (a study's nodes share the architecture). ReadReferenceFile returns
// nullptr when the file was built for another key and throws ScenarioError naming the file
// when it is not one WriteReferenceFile wrote (or is truncated). The write is atomic.
std::string ReferenceKey(const Scenario& scenario);
std::string ReferenceFileName(const std::string& key);  // "reference_<digest of key>.bin"
void WriteReferenceFile(const std::string& path, const Reference& ref, const std::string& key);
std::shared_ptr<const Reference> ReadReferenceFile(const std::string& path, const std::string& key);
// The same from the file's bytes (`path` names it in the messages). The file ends with a CRC-32
// of everything before it: a damaged or truncated file is refused before anything is read
// from it; so are NaN or inf in any array, a rotation that is not a unit quaternion, and a dt
// or sample count that contradicts the key's rate and duration.
std::shared_ptr<const Reference> ParseReferenceFile(const std::string& bytes,
                                                    const std::string& path,
                                                    const std::string& key);

}  // namespace armlab::sim

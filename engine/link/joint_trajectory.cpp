#include "engine/link/joint_trajectory.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "engine/link/real_limits.h"
#include "engine/model/input_file.h"
#include "engine/model/r7_mapping.h"

namespace armlab::link {
namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kMaxTrajectorySeconds = 3600.0;  // as armlab link's --duration
}  // namespace

JointTrajectory JointTrajectory::LoadCsv(const std::string& path) {
  std::istringstream in;
  try {
    in.str(ReadInputFile(path, kTrajectoryCsvFile));
  } catch (const InputFileError& e) {
    throw LinkError(std::string("trajectory ") + e.what());  // the link's configuration errors
  }
  JointTrajectory tr;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos || line[0] == '#') continue;
    std::vector<std::string> fields;
    {
      std::stringstream ss(line);
      std::string field;
      while (std::getline(ss, field, ',')) fields.push_back(field);
    }
    const auto number = [](const std::string& f, double* v) {
      char* end = nullptr;
      *v = std::strtod(f.c_str(), &end);
      while (end && (*end == ' ' || *end == '\t')) ++end;
      // The whole field: a NUL inside ends strtod, not the field.
      return end != f.c_str() && end == f.c_str() + f.size() && std::isfinite(*v);
    };
    double v[7];
    if (tr.t_.empty() && !fields.empty() && !number(fields[0], &v[0])) continue;  // header
    const int n = static_cast<int>(fields.size());
    for (int i = 0; i < std::min(n, 7); ++i)
      if (!number(fields[static_cast<std::size_t>(i)], &v[i]))
        throw LinkError("trajectory " + path + ":" + std::to_string(line_no) + ": column " +
                        std::to_string(i + 1) + " `" + fields[static_cast<std::size_t>(i)] +
                        "` is not a finite number");
    if (n != 7)
      throw LinkError("trajectory " + path + ":" + std::to_string(line_no) +
                      ": expected 7 columns " + "(time_s and 6 D-H joint angles in rad), found " +
                      std::to_string(n));
    if (tr.t_.empty() && std::abs(v[0]) > 1e-12)
      throw LinkError("trajectory " + path + ":" + std::to_string(line_no) +
                      ": the first time must be 0");
    if (!tr.t_.empty() && !(v[0] > tr.t_.back()))
      throw LinkError("trajectory " + path + ":" + std::to_string(line_no) +
                      ": times must increase");
    if (v[0] > kMaxTrajectorySeconds) {  // the work bound of a link run (armlab link --duration)
      std::ostringstream os;
      os << "trajectory " << path << ":" << line_no << ": time " << v[0] << " s is beyond the "
         << kMaxTrajectorySeconds << " s a link run may last";
      throw LinkError(os.str());
    }
    tr.t_.push_back(v[0]);
    DhJoints q;
    for (int j = 0; j < 6; ++j) q[j] = v[j + 1];
    tr.q_.push_back(q);
  }
  if (tr.t_.size() < 2)
    throw LinkError("trajectory " + path + ": needs at least 2 rows of time_s,q1..q6");
  return tr;
}

JointTrajectory JointTrajectory::Spiral(const DhJoints& center, double duration_s, double rate_hz) {
  JointTrajectory tr;
  const double w = kPi;  // 0.5 Hz
  const int n = std::max(2, static_cast<int>(std::ceil(duration_s * rate_hz)) + 1);
  // Radius per joint: 0.05 rad, half the velocity limit at this frequency, and what fits in
  // the real joint limits around the centre (a joint moves over [c - 2a, c + 2a] at most).
  const Eigen::Matrix<double, 6, 1> c_real = R7Mapping::Fitted().ToReal(center);
  std::array<double, 6> amp{};
  for (int j = 0; j < 6; ++j) {
    const double room = std::min(kRealUpper[j] - c_real[j], c_real[j] - kRealLower[j]);
    amp[j] = std::max(0.0, std::min({0.05, 0.5 * kRealVelocity[j] / w, 0.5 * room}));
  }
  for (int k = 0; k < n; ++k) {
    const double t = duration_s * k / (n - 1);
    const double grow = duration_s > 0.0 ? t / duration_s : 0.0;
    DhJoints q = center;
    for (int j = 0; j < 6; ++j) {
      const double a = amp[j] * grow;
      q[j] += (j % 2 == 0) ? a * std::sin(w * t) : a * (std::cos(w * t) - 1.0);
    }
    tr.t_.push_back(t);
    tr.q_.push_back(q);
  }
  return tr;
}

JointTrajectory JointTrajectory::FromSamples(std::vector<double> t, std::vector<DhJoints> q,
                                             const std::string& what) {
  if (t.size() < 2 || t.size() != q.size())
    throw LinkError(what + ": needs at least 2 samples of time and joints");
  if (std::abs(t[0]) > 1e-12) throw LinkError(what + ": the first time must be 0");
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (k > 0 && !(t[k] > t[k - 1]))
      throw LinkError(what + ": times must increase (sample " + std::to_string(k) + ")");
    if (!q[k].allFinite())
      throw LinkError(what + ": non-finite joints at t = " + std::to_string(t[k]) + " s");
  }
  JointTrajectory tr;
  tr.t_ = std::move(t);
  tr.q_ = std::move(q);
  return tr;
}

double JointTrajectory::OutsideRealLimits(const DhJoints& q, int* joint) {
  const Eigen::Matrix<double, 6, 1> r = R7Mapping::Fitted().ToReal(q);
  double worst = 0.0;
  for (int j = 0; j < 6; ++j) {
    const double out = std::max(kRealLower[j] - r[j], r[j] - kRealUpper[j]);
    if (out > worst) {
      worst = out;
      *joint = j;
    }
  }
  return worst;
}

double JointTrajectory::OutsideRealLimits(int* joint, double* at_s) const {
  double worst = 0.0;
  for (std::size_t k = 0; k < t_.size(); ++k) {
    int j = 0;
    const double out = OutsideRealLimits(q_[k], &j);
    if (out > worst) {
      worst = out;
      if (joint) *joint = j;
      if (at_s) *at_s = t_[k];
    }
  }
  return worst;
}

std::string JointTrajectory::LimitsNote(double out, int joint, double at_s) {
  char text[192];
  std::snprintf(text, sizeof text,
                "q_d leaves the real joint limits by up to %.4f rad (%s at t = %.2f s); the link "
                "clamps those targets",
                out, kRealJointNames[std::clamp(joint, 0, kRealJoints - 1)], at_s);
  return text;
}

bool JointTrajectory::Sample(double t, DhJoints* q_d) const {
  if (t_.empty() || t > t_.back() || !(t >= 0.0)) return false;
  const auto it = std::upper_bound(t_.begin(), t_.end(), t);
  if (it == t_.end()) {
    *q_d = q_.back();
    return true;
  }
  const std::size_t i = static_cast<std::size_t>(it - t_.begin());
  const double a = (t - t_[i - 1]) / (t_[i] - t_[i - 1]);
  *q_d = (1.0 - a) * q_[i - 1] + a * q_[i];
  return true;
}

DesiredTrajectory JointTrajectory::AsFunction() const {
  const auto self = std::make_shared<const JointTrajectory>(*this);
  return [self](double t, DhJoints* q_d) { return self->Sample(t, q_d); };
}

}  // namespace armlab::link

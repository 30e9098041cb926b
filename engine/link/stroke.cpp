#include "engine/link/stroke.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "engine/link/link_error.h"
#include "engine/model/input_file.h"

namespace armlab::link {
namespace {

constexpr double kPi = 3.14159265358979323846;
double Deg(double rad) { return rad * 180.0 / kPi; }
double Rad(double deg) { return deg * kPi / 180.0; }

std::string Trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\r' || s[b] == '\n')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r' || s[e - 1] == '\n'))
    --e;
  return s.substr(b, e - b);
}

bool ParseDouble(const std::string& text, double* value) {
  const std::string t = Trim(text);
  if (t.empty()) return false;
  char* end = nullptr;
  *value = std::strtod(t.c_str(), &end);
  return end == t.c_str() + t.size() && std::isfinite(*value);
}

std::int16_t ToWire(double value) {
  const double r = std::round(value);
  if (!(r >= -32768.0)) return -32768;  // also NaN
  if (r > 32767.0) return 32767;
  return static_cast<std::int16_t>(r);
}

// Interpolates y(x) on strictly increasing xs, clamped.
double Interp(const std::vector<double>& xs, const std::vector<double>& ys, double x) {
  if (!(x > xs.front())) return ys.front();
  if (x >= xs.back()) return ys.back();
  const auto it = std::upper_bound(xs.begin(), xs.end(), x);
  const std::size_t i = static_cast<std::size_t>(it - xs.begin());
  const double t = (x - xs[i - 1]) / (xs[i] - xs[i - 1]);
  return ys[i - 1] + t * (ys[i] - ys[i - 1]);
}

}  // namespace

StrokeTable StrokeTable::Load(const std::string& path) {
  std::istringstream in;
  try {
    in.str(ReadInputFile(path, InputKind{"stroke table", 16 * kMiB}));
  } catch (const InputFileError& e) {
    throw LinkError(std::string("stroke table ") + e.what());  // the link's configuration errors
  }
  std::vector<double> a, s;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string t = Trim(line);
    if (t.empty() || t[0] == '#') continue;
    const std::size_t comma = t.find(',');
    double angle = 0.0, stroke = 0.0;
    const bool ok = comma != std::string::npos && ParseDouble(t.substr(0, comma), &angle) &&
                    ParseDouble(t.substr(comma + 1), &stroke);
    if (!ok) {
      if (a.empty() && line_no == 1) continue;  // header row
      throw LinkError("stroke table " + path + ":" + std::to_string(line_no) +
                      ": expected `angle_deg,stroke_mm`, found `" + t + "`");
    }
    if (!a.empty() && !(angle > a.back()))
      throw LinkError("stroke table " + path + ":" + std::to_string(line_no) +
                      ": angles must increase (" + std::to_string(angle) + " after " +
                      std::to_string(a.back()) + ")");
    a.push_back(angle);
    s.push_back(stroke);
  }
  const std::size_t slash = path.find_last_of('/');
  try {
    return FromPoints(std::move(a), std::move(s),
                      slash == std::string::npos ? path : path.substr(slash + 1));
  } catch (const LinkError& e) {
    throw LinkError("stroke table " + path + ": " + e.what());
  }
}

StrokeTable StrokeTable::FromPoints(std::vector<double> angle_deg, std::vector<double> stroke_mm,
                                    const std::string& name) {
  StrokeTable t;
  t.angle_ = std::move(angle_deg);
  t.stroke_ = std::move(stroke_mm);
  t.name_ = name;
  t.Validate();
  return t;
}

StrokeTable StrokeTable::Linear(double lo_deg, double hi_deg, double slope_mm_per_deg,
                                const std::string& name) {
  return FromPoints({lo_deg, hi_deg}, {slope_mm_per_deg * lo_deg, slope_mm_per_deg * hi_deg}, name);
}

void StrokeTable::Validate() {
  if (angle_.size() < 2 || angle_.size() != stroke_.size())
    throw LinkError("needs at least 2 rows of angle_deg,stroke_mm");
  for (std::size_t i = 1; i < angle_.size(); ++i)
    if (!(angle_[i] > angle_[i - 1])) throw LinkError("angles must be strictly increasing");
  increasing_ = stroke_[1] > stroke_[0];
  for (std::size_t i = 1; i < stroke_.size(); ++i) {
    const bool up = stroke_[i] > stroke_[i - 1];
    const bool down = stroke_[i] < stroke_[i - 1];
    if (!(increasing_ ? up : down))
      throw LinkError("strokes must be strictly monotonic (row " + std::to_string(i + 1) +
                      ", angle " + std::to_string(angle_[i]) + ")");
  }
}

double StrokeTable::Stroke(double deg) const { return Interp(angle_, stroke_, deg); }

double StrokeTable::Angle(double stroke) const {
  if (increasing_) return Interp(stroke_, angle_, stroke);
  // Decreasing strokes: interpolate on the negated strokes (increasing).
  const std::size_t n = stroke_.size();
  const double x = -stroke;
  if (!(x > -stroke_.front())) return angle_.front();
  if (x >= -stroke_.back()) return angle_.back();
  std::size_t lo = 0, hi = n - 1;  // -stroke_[lo] <= x < -stroke_[hi]
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    if (-stroke_[mid] <= x) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  const double t = (x + stroke_[lo]) / (stroke_[lo] - stroke_[hi]);
  return angle_[lo] + t * (angle_[hi] - angle_[lo]);
}

StrokeModel StrokeModel::FromDirectory(const std::string& dir) {
  StrokeModel m;
  const auto load = [&](const char* file) { return StrokeTable::Load(dir + "/" + file); };
  m.shoulder_p = load("shoulder_p.csv");
  m.shoulder_r = load("shoulder_r.csv");
  m.elbow_p = load("elbow_p.csv");
  m.wrist_p = load("wrist_p.csv");
  m.wrist_r = load("wrist_r.csv");
  m.description_ = "stroke tables from " + dir;
  return m;
}

StrokeModel StrokeModel::BuiltinLinear() {
  StrokeModel m;
  m.shoulder_p = StrokeTable::Linear(-20.0, 89.0, -0.5, "builtin shoulder_p");
  m.shoulder_r = StrokeTable::Linear(0.0, 90.0, 0.55, "builtin shoulder_r");
  m.elbow_p = StrokeTable::Linear(0.0, 180.0, -0.24, "builtin elbow_p");
  m.wrist_p = StrokeTable::Linear(-20.0, 20.0, 0.37, "builtin wrist_p");
  m.wrist_r = StrokeTable::Linear(-30.0, 90.0, -0.14, "builtin wrist_r");
  m.description_ = "built-in linear stroke model";
  return m;
}

void StrokeModel::ToSlots(const RealJoints& q, SlotValues* slots) const {
  SlotValues& s = *slots;
  s[kSlotShoulderP] = ToWire(100.0 * shoulder_p.Stroke(-Deg(q[kShoulderP])));
  s[kSlotShoulderR] = ToWire(100.0 * shoulder_r.Stroke(-Deg(q[kShoulderR])));
  s[kSlotShoulderY] = ToWire(-100.0 * Deg(q[kShoulderY]));
  s[kSlotElbow] = ToWire(100.0 * elbow_p.Stroke(180.0 + Deg(q[kElbow])));
  s[kSlotWristY] = ToWire(-100.0 * Deg(q[kWristY]));
  const double s1 = wrist_r.Stroke(Deg(q[kWristR]));
  const double s2 = wrist_p.Stroke(-Deg(q[kWristP]));
  s[kSlotWrist1] = ToWire(100.0 * (s1 - s2));
  s[kSlotWrist2] = ToWire(100.0 * (s1 + s2));
}

RealJoints StrokeModel::FromSlots(const SlotValues& s) const {
  RealJoints q{};
  q[kShoulderP] = -Rad(shoulder_p.Angle(0.01 * s[kSlotShoulderP]));
  q[kShoulderR] = -Rad(shoulder_r.Angle(0.01 * s[kSlotShoulderR]));
  q[kShoulderY] = -Rad(0.01 * s[kSlotShoulderY]);
  q[kElbow] = -kPi + Rad(elbow_p.Angle(0.01 * s[kSlotElbow]));
  q[kWristY] = -Rad(0.01 * s[kSlotWristY]);
  const double s8 = s[kSlotWrist1], s9 = s[kSlotWrist2];
  q[kWristP] = -Rad(wrist_p.Angle(0.01 * (s9 - s8) / 2.0));
  q[kWristR] = Rad(wrist_r.Angle(0.01 * (s9 + s8) / 2.0));
  return q;
}

RealJoints StrokeModel::WireLsb(const RealJoints& q) const {
  SlotValues base;
  base.fill(0);
  ToSlots(q, &base);
  const RealJoints q0 = FromSlots(base);
  RealJoints lsb{};
  for (int i = kSlotShoulderP; i <= kSlotWrist2; ++i) {
    for (const int d : {-1, 1}) {
      SlotValues s = base;
      const int v = s[i] + d;
      if (v < -32768 || v > 32767 || v == kSlotKeep) continue;
      s[i] = static_cast<std::int16_t>(v);
      const RealJoints q1 = FromSlots(s);
      for (int j = 0; j < kRealJoints; ++j) lsb[j] = std::max(lsb[j], std::abs(q1[j] - q0[j]));
    }
  }
  return lsb;
}

std::size_t EncodeArmServo(bool on, std::uint8_t* out, std::size_t cap) {
  std::array<std::uint16_t, kSlots + 1> w{};
  w.fill(static_cast<std::uint16_t>(kSlotKeep));
  for (int i = kSlotShoulderP; i <= kSlotWrist2; ++i) w[i] = on ? 1 : 0;
  return EncodeWords(kCmdServo, 0, w.data(), kSlots + 1, out, cap);
}

}  // namespace armlab::link

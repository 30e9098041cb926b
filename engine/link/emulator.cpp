#include "engine/link/emulator.h"

#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <stdlib.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "engine/link/link_error.h"
#include "engine/rt/realtime.h"

namespace armlab::link {
namespace {

constexpr double kMaxFaultTime = 1e6;  // s: about 11.6 days

constexpr const char* kFaultNames[kFaultKinds] = {
    "no_reply", "late_reply",  "bad_checksum",    "truncated", "garbage", "estop",
    "step_out", "temperature", "protective_stop", "power",     "hangup"};

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::uint64_t SplitMix(std::uint64_t* s) {
  std::uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// A plain decimal number ("1.5", "2e-3"): no hex, no inf/nan, no underflow or overflow.
bool ParseNumber(const std::string& text, double* v) {
  if (text.empty() || text.size() > 32) return false;
  for (const char c : text)
    if (!std::isdigit(static_cast<unsigned char>(c)) && c != '.' && c != 'e' && c != 'E' &&
        c != '-' && c != '+')
      return false;
  char* end = nullptr;
  errno = 0;
  *v = std::strtod(text.c_str(), &end);
  return end == text.c_str() + text.size() && errno == 0 && std::isfinite(*v);
}

}  // namespace

const char* ToString(FaultKind kind) {
  const int i = static_cast<int>(kind);
  return i >= 0 && i < kFaultKinds ? kFaultNames[i] : "?";
}

std::vector<Fault> ParseFaultSpec(const std::string& spec) {
  std::vector<Fault> out;
  std::string all = spec;
  all.erase(std::remove_if(all.begin(), all.end(), ::isspace), all.end());
  if (all.empty()) return out;  // no faults
  std::stringstream ss(all);
  std::string token;
  int item = 0;
  const auto bad = [&](const std::string& why) {
    const std::string shown = token.size() > 60 ? token.substr(0, 60) + "..." : token;
    return LinkError("fault spec: item " + std::to_string(item) + " `" + shown + "`: " + why +
                     " (expected KIND@START[+DURATION][:PARAM], comma separated, times in s, "
                     "KIND one of no_reply, late_reply, bad_checksum, truncated, garbage, estop, "
                     "step_out, temperature, protective_stop, power, hangup)");
  };
  // getline drops a trailing empty item: count the commas instead.
  const long items = std::count(all.begin(), all.end(), ',') + 1;
  for (item = 1; item <= items; ++item) {
    if (!std::getline(ss, token, ',')) token.clear();
    if (token.empty()) throw bad("empty item");
    const std::size_t at = token.find('@');
    if (at == std::string::npos) throw bad("missing @START");
    const std::string name = token.substr(0, at);
    Fault f;
    int kind = -1;
    for (int i = 0; i < kFaultKinds; ++i)
      if (name == kFaultNames[i]) kind = i;
    if (kind < 0) throw bad("unknown fault kind `" + name + "`");
    f.kind = static_cast<FaultKind>(kind);
    std::string rest = token.substr(at + 1);
    std::string param_text, dur_text;
    bool has_param = false, has_dur = false;
    if (const std::size_t c = rest.find(':'); c != std::string::npos) {
      param_text = rest.substr(c + 1);
      rest = rest.substr(0, c);
      has_param = true;
    }
    // '+' after the first character: the sign of an exponent ("1e+2") is part of the number.
    for (std::size_t p = 1; p < rest.size(); ++p) {
      if (rest[p] == '+' && rest[p - 1] != 'e' && rest[p - 1] != 'E') {
        dur_text = rest.substr(p + 1);
        rest = rest.substr(0, p);
        has_dur = true;
        break;
      }
    }
    if (!ParseNumber(rest, &f.at_s) || f.at_s < 0.0 || f.at_s > kMaxFaultTime)
      throw bad("bad START `" + rest + "` (a decimal number of seconds, 0.." +
                std::to_string(static_cast<int>(kMaxFaultTime)) + ")");
    if (has_dur && (!ParseNumber(dur_text, &f.duration_s) || f.duration_s <= 0.0 ||
                    f.duration_s > kMaxFaultTime))
      throw bad("bad DURATION `" + dur_text + "` (a decimal number of seconds > 0)");
    f.param = f.kind == FaultKind::kLateReply     ? 0.1
              : f.kind == FaultKind::kTemperature ? 80.0
                                                  : 0.0;
    if (has_param) {
      if (f.kind != FaultKind::kLateReply && f.kind != FaultKind::kTemperature)
        throw bad("this kind takes no :PARAM");
      const double max_param = f.kind == FaultKind::kLateReply ? 10.0 : 1000.0;
      if (!ParseNumber(param_text, &f.param) || f.param <= 0.0 || f.param > max_param)
        throw bad("bad PARAM `" + param_text + "` (a decimal number > 0, at most " +
                  std::to_string(static_cast<int>(max_param)) + ")");
    }
    out.push_back(f);
  }
  return out;
}

BoardEmulator::BoardEmulator(EmulatorConfig config)
    : config_(std::move(config)),
      faults_(ParseFaultSpec(config_.faults)),
      model_(config_.tables_dir.empty() ? StrokeModel::BuiltinLinear()
                                        : StrokeModel::FromDirectory(config_.tables_dir)),
      rng_(config_.seed) {
  for (int j = 0; j < kRealJoints; ++j)
    pose_[j] = std::clamp(config_.initial_pose[j], kRealLower[j], kRealUpper[j]);
  target_ = pose_;
  model_.ToSlots(pose_, &slots_);
  for (int i = 0; i < kSlots; ++i) slot_pos_[i] = slot_target_[i] = slots_[i];
  onset_.fill(-1.0);
  if (config_.log_capacity == 0) throw LinkError("emulator: log_capacity must be at least 1");
  log_.reserve(std::min<std::size_t>(config_.log_capacity, 1 << 14));
  pending_.reserve(64);
}

BoardEmulator::~BoardEmulator() { Stop(); }

void BoardEmulator::Start() {
  if (thread_.joinable()) return;
  if (config_.socket_pair) {
    OpenSocketPair();
  } else {
    OpenPty();
  }
  ::fcntl(master_fd_, F_SETFL, ::fcntl(master_fd_, F_GETFL) | O_NONBLOCK);
  stop_ = false;
  hung_up_ = false;
  thread_ = std::thread([this] { Run(); });
}

// The board's end is master_fd_; the link's, client_fd_ (TakeClientFd()).
void BoardEmulator::OpenSocketPair() {
  int sv[2] = {-1, -1};
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0)
    throw LinkError(std::string("emulator: socketpair: ") + std::strerror(errno));
  master_fd_ = sv[0];
  client_fd_ = sv[1];
  slave_path_ = "emu (socket pair)";
}

// The board's end is the pty master; the slave (device()) is kept open so that the master
// never sees EIO while no client has it open.
void BoardEmulator::OpenPty() {
  const int m = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (m < 0) throw LinkError(std::string("emulator: posix_openpt: ") + std::strerror(errno));
  char name[128] = {0};
  if (::grantpt(m) != 0 || ::unlockpt(m) != 0 || ::ptsname_r(m, name, sizeof(name)) != 0) {
    const int e = errno;
    ::close(m);
    throw LinkError(std::string("emulator: cannot set up the pseudo-terminal: ") +
                    std::strerror(e));
  }
  const int s = ::open(name, O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (s < 0) {
    const int e = errno;
    ::close(m);
    throw LinkError(std::string("emulator: cannot open ") + name + ": " + std::strerror(e));
  }
  termios tio{};
  if (::tcgetattr(s, &tio) == 0) {
    ::cfmakeraw(&tio);
    ::tcsetattr(s, TCSANOW, &tio);
  }
  master_fd_ = m;
  slave_keep_fd_ = s;
  slave_path_ = name;
}

void BoardEmulator::Stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  if (master_fd_ >= 0) ::close(master_fd_);
  if (slave_keep_fd_ >= 0) ::close(slave_keep_fd_);
  if (client_fd_ >= 0) ::close(client_fd_);
  master_fd_ = slave_keep_fd_ = client_fd_ = -1;
}

void BoardEmulator::HangUp() {
  // Closing the master hangs the slave up: the link sees POLLHUP / EIO as with a pulled cable
  // (on a socket pair: end of file and POLLHUP).
  if (slave_keep_fd_ >= 0) ::close(slave_keep_fd_);
  if (master_fd_ >= 0) ::close(master_fd_);
  master_fd_ = slave_keep_fd_ = -1;
  hung_up_ = true;
}

bool BoardEmulator::Active(FaultKind k, double t) const {
  for (const Fault& f : faults_)
    if (f.kind == k && t >= f.at_s && t < f.at_s + f.duration_s) return true;
  return false;
}

void BoardEmulator::Advance(double t) {
  const double dt = t - last_advance_;
  last_advance_ = t;
  if (dt <= 0.0) return;
  for (int j = 0; j < kRealJoints; ++j) {
    const double d = target_[j] - pose_[j];
    const double step = speed_[j] * dt;
    pose_[j] = std::abs(d) <= step ? target_[j] : pose_[j] + std::copysign(step, d);
    pose_[j] = std::clamp(pose_[j], kRealLower[j], kRealUpper[j]);  // mechanical stops
  }
  for (int i = 0; i < kSlots; ++i) {
    if (i >= kSlotShoulderP && i <= kSlotWrist2) continue;
    const double d = slot_target_[i] - slot_pos_[i];
    const double step = slot_speed_[i] * dt;
    slot_pos_[i] = std::abs(d) <= step ? slot_target_[i] : slot_pos_[i] + std::copysign(step, d);
    slots_[i] = static_cast<std::int16_t>(std::lround(slot_pos_[i]));
  }
}

std::uint16_t BoardEmulator::StatusWord() const {
  const double t = last_advance_;
  std::uint16_t can1 = 0, can2 = 0;
  if (Active(FaultKind::kEstop, t)) {
    can1 |= kStatusConnection | kStatusCalibration;
    can2 |= kStatusConnection | kStatusCalibration;
  }
  if (step_out_latched_) can1 |= kStatusStepOut;
  if (Active(FaultKind::kTemperature, t)) can1 |= kStatusTemperature;
  if (Active(FaultKind::kProtectiveStop, t)) can1 |= kStatusProtectiveStop;
  if (Active(FaultKind::kPower, t)) can1 |= kStatusPower;
  return static_cast<std::uint16_t>((can1 << 8) | can2);
}

std::size_t BoardEmulator::BuildReply(const Frame& f, std::uint8_t* out, std::size_t cap) const {
  std::array<std::uint16_t, kSlots + 1> w{};
  if (f.cmd == kCmdServo && !config_.answers_servo) return 0;
  switch (f.cmd) {
    case kCmdMoveAll:
    case kCmdServo:
    case kCmdReadPositions: {
      SlotValues pos = slots_;
      model_.ToSlots(pose_, &pos);
      for (int i = 0; i < kSlots; ++i) w[i] = static_cast<std::uint16_t>(pos[i]);
      w[kSlots] = StatusWord();
      return EncodeWords(f.cmd, 0, w.data(), kSlots + 1, out, cap);
    }
    case kCmdReadCurrents: {
      // A simple load model: 0.1 A per rad/s of commanded speed plus 0.2 A holding, in mA.
      for (int j = 0; j < kRealJoints; ++j)
        w[kSlotShoulderP + j] =
            static_cast<std::uint16_t>(servo_on_ ? 200.0 + 100.0 * speed_[j] : 0.0);
      w[kSlots] = StatusWord();
      return EncodeWords(f.cmd, 0, w.data(), kSlots + 1, out, cap);
    }
    case kCmdReadTempVolt: {
      double temp = 35.0;
      for (const Fault& ft : faults_)
        if (ft.kind == FaultKind::kTemperature && Active(ft.kind, last_advance_)) temp = ft.param;
      for (int i = 0; i < kSlots; ++i) w[i] = static_cast<std::uint16_t>(std::lround(temp));
      w[kSlots] = 2400;  // 24.00 V supply
      return EncodeWords(f.cmd, 0, w.data(), kSlots + 1, out, cap);
    }
    case kCmdStatus: {
      const std::uint16_t st = StatusWord();
      for (int i = kSlotShoulderP; i <= kSlotWrist2; ++i) w[i] = st;
      w[kSlots] = st;
      return EncodeWords(f.cmd, f.num, w.data(), kSlots + 1, out, cap);
    }
    case kCmdVersion: {
      const std::uint8_t v[5] = {'E', 'M', 'U', 1, 0};  // "EMU" 1.0
      return EncodeFrame(kCmdVersion, 0, v, 5, out, cap);
    }
    default:
      return 0;
  }
}

void BoardEmulator::Handle(const Frame& f, double t) {
  EmulatorFrame rec;
  rec.t_s = t;
  rec.cmd = f.cmd;
  rec.num = f.num;
  rec.servo_on = servo_on_;
  rec.measured = pose_;
  if (f.cmd == kCmdMoveAll && f.WordCount() == kSlots + 1) {
    SlotValues wanted = slots_;
    model_.ToSlots(target_, &wanted);
    bool arm = false;
    for (int i = 0; i < kSlots; ++i) {
      const auto v = static_cast<std::int16_t>(f.Word(i));
      if (v == kSlotKeep) continue;
      wanted[i] = v;
      if (i >= kSlotShoulderP && i <= kSlotWrist2) {
        arm = true;
      } else if (servo_on_) {
        slot_target_[i] = v;  // other slots: linear in wire units over the move time
        slot_speed_[i] = std::abs(v - slot_pos_[i]) / (0.01 * std::max<int>(1, f.Word(kSlots)));
      }
    }
    rec.time_10ms = f.Word(kSlots);
    if (arm) {
      rec.motion = true;
      rec.target = model_.FromSlots(wanted);
      rec.first_motion = servo_on_ && !armed_since_servo_on_;
      if (servo_on_) {
        armed_since_servo_on_ = true;
        const double tau = 0.01 * std::max<int>(1, rec.time_10ms);
        for (int j = 0; j < kRealJoints; ++j) {
          target_[j] = rec.target[j];
          speed_[j] = std::min(std::abs(target_[j] - pose_[j]) / tau, kRealVelocity[j]);
        }
      }
    }
  } else if (f.cmd == kCmdServo && f.WordCount() >= kSlots) {
    const std::uint16_t v = f.Word(kSlotShoulderP);
    if (v != static_cast<std::uint16_t>(kSlotKeep)) {
      const bool on = v != 0;
      if (on && !servo_on_) armed_since_servo_on_ = false;
      servo_on_ = on;
      if (!on) {
        target_ = pose_;
        speed_.fill(0.0);
      }
    }
  } else if (f.cmd == kCmdStatus && f.num == 0xFF) {
    step_out_latched_ = Active(FaultKind::kStepOut, t);
  }

  if (Active(FaultKind::kStepOut, t)) step_out_latched_ = true;
  std::uint32_t mask = 0;
  for (int k = 0; k < kFaultKinds; ++k)
    if (Active(static_cast<FaultKind>(k), t)) mask |= 1u << k;
  rec.faults = mask;
  Keep(rec);

  if (mask & (1u << static_cast<int>(FaultKind::kHangUp))) {
    onset_[static_cast<int>(FaultKind::kHangUp)] = t;
    HangUp();
    return;
  }
  for (int k = 0; k < kFaultKinds; ++k)
    if ((mask & (1u << k)) && onset_[k] < 0.0) onset_[k] = t;
  if (mask & (1u << static_cast<int>(FaultKind::kNoReply))) return;

  Pending p;
  p.due_s = t;
  std::size_t at = 0;
  if (mask & (1u << static_cast<int>(FaultKind::kGarbage))) {
    const std::size_t n = 1 + SplitMix(&rng_) % 40;
    for (std::size_t i = 0; i < n; ++i) p.bytes[at++] = static_cast<std::uint8_t>(SplitMix(&rng_));
  }
  std::size_t n = BuildReply(f, p.bytes.data() + at, p.bytes.size() - at);
  if (n == 0) return;  // a command the board does not answer
  if (mask & (1u << static_cast<int>(FaultKind::kBadChecksum))) p.bytes[at + n - 1] ^= 0x5A;
  if (mask & (1u << static_cast<int>(FaultKind::kTruncated))) n /= 2;
  p.size = at + n;
  if (mask & (1u << static_cast<int>(FaultKind::kLateReply))) {
    for (const Fault& ft : faults_)
      if (ft.kind == FaultKind::kLateReply && Active(ft.kind, t)) p.due_s = t + ft.param;
    pending_.push_back(p);
    return;
  }
  Transmit(p.bytes.data(), p.size);
}

void BoardEmulator::Transmit(const std::uint8_t* data, std::size_t n) {
  std::size_t done = 0;
  int spins = 0;
  while (done < n && master_fd_ >= 0) {
    // A socket pair's closed end fails the send (EPIPE) instead of raising SIGPIPE.
    const ssize_t w = config_.socket_pair ? ::send(master_fd_, data + done, n - done, MSG_NOSIGNAL)
                                          : ::write(master_fd_, data + done, n - done);
    if (w > 0) {
      done += static_cast<std::size_t>(w);
    } else if (w < 0 && (errno == EAGAIN || errno == EINTR) && ++spins < 20) {
      pollfd p{master_fd_, POLLOUT, 0};
      ::poll(&p, 1, 1);
    } else {
      return;  // nobody reads: drop the answer, as a board would
    }
  }
}

void BoardEmulator::Run() {
  pthread_setname_np(pthread_self(), "armlab-emu");
  if (config_.realtime_priority > 0)
    rt::SetThreadPriority(config_.realtime_priority);  // best effort
  const double start = Now();
  FrameParser parser(FrameParser::Side::kCommands);
  std::array<std::uint8_t, 1024> buf{};
  Frame f;
  while (!stop_.load() && master_fd_ >= 0) {
    double next_due = -1.0;
    {
      std::lock_guard<rt::PiMutex> lock(mutex_);
      const double t = started_clock_ ? Now() - start - t0_ : 0.0;
      if (started_clock_) Advance(t);
      for (std::size_t i = 0; i < pending_.size();) {
        if (pending_[i].due_s <= t) {
          Transmit(pending_[i].bytes.data(), pending_[i].size);
          pending_.erase(pending_.begin() + static_cast<long>(i));
        } else {
          next_due = next_due < 0.0 ? pending_[i].due_s : std::min(next_due, pending_[i].due_s);
          ++i;
        }
      }
      // A hang-up scheduled while nothing is received still happens on time.
      if (started_clock_ && Active(FaultKind::kHangUp, t)) {
        onset_[static_cast<int>(FaultKind::kHangUp)] = t;
        HangUp();
        break;
      }
    }
    pollfd p{master_fd_, POLLIN, 0};
    ::poll(&p, 1, 1);
    if (!(p.revents & POLLIN)) continue;
    const ssize_t n = ::read(master_fd_, buf.data(), buf.size());
    if (n == 0 && config_.socket_pair) break;  // the link closed its end of the pair
    if (n <= 0) continue;
    std::lock_guard<rt::PiMutex> lock(mutex_);
    if (!started_clock_) {
      started_clock_ = true;
      t0_ = Now() - start;
      last_advance_ = 0.0;
    }
    const double t = Now() - start - t0_;
    Advance(t);
    parser.Push(buf.data(), static_cast<std::size_t>(n));
    while (master_fd_ >= 0 && parser.Next(&f)) Handle(f, t);
  }
}

std::vector<EmulatorFrame> BoardEmulator::Log() const {
  std::lock_guard<rt::PiMutex> lock(mutex_);
  std::vector<EmulatorFrame> out;
  out.reserve(log_.size());
  out.insert(out.end(), log_.begin() + static_cast<long>(log_head_), log_.end());
  out.insert(out.end(), log_.begin(), log_.begin() + static_cast<long>(log_head_));
  return out;
}

RealJoints BoardEmulator::Pose() const {
  std::lock_guard<rt::PiMutex> lock(mutex_);
  return pose_;
}

bool BoardEmulator::ServoOn() const {
  std::lock_guard<rt::PiMutex> lock(mutex_);
  return servo_on_;
}

double BoardEmulator::FaultOnset(FaultKind kind) const {
  std::lock_guard<rt::PiMutex> lock(mutex_);
  return onset_[static_cast<int>(kind)];
}

void BoardEmulator::Keep(const EmulatorFrame& rec) {
  ++frames_received_;
  AuditFrame(rec);
  if (log_.size() < config_.log_capacity) {
    log_.push_back(rec);
    return;
  }
  log_[log_head_] = rec;
  log_head_ = (log_head_ + 1) % log_.size();
}

std::size_t BoardEmulator::FramesReceived() const {
  std::lock_guard<rt::PiMutex> lock(mutex_);
  return frames_received_;
}

EmulatorAudit BoardEmulator::Audit() const {
  std::lock_guard<rt::PiMutex> lock(mutex_);
  return audit_;
}

// One frame into the audit, in the order received (caller holds the mutex).
void BoardEmulator::AuditFrame(const EmulatorFrame& r) {
  EmulatorAudit& a = audit_;
  ++a.frames;
  char text[256];
  const auto violate = [&](int j, const char* what, double value, double bound) {
    if (!a.first_violation.empty()) return;
    std::snprintf(text, sizeof(text), "t=%.3f s %s: %s %.6f rad, bound %.6f rad", r.t_s,
                  kRealJointNames[j], what, value, bound);
    a.first_violation = text;
  };
  if (r.cmd == kCmdServo) audit_have_prev_ = false;
  if (!r.motion) return;
  ++a.motion_commands;
  if (!r.servo_on) {
    ++a.while_servo_off;
    if (a.first_violation.empty()) a.first_violation = "motion command with the servo off";
    return;
  }
  const double tau = 0.01 * std::max<int>(1, r.time_10ms);
  const RealJoints lsb = model_.WireLsb(r.target);  // the rounding a wire value may carry
  bool outside = false, fast = false, jump = false;
  for (int j = 0; j < kRealJoints; ++j) {
    if (r.target[j] < kRealLower[j] - lsb[j]) {
      outside = true;
      violate(j, "target below the lower limit:", r.target[j], kRealLower[j]);
    } else if (r.target[j] > kRealUpper[j] + lsb[j]) {
      outside = true;
      violate(j, "target above the upper limit:", r.target[j], kRealUpper[j]);
    }
    const double bound = kRealVelocity[j] * tau;
    const bool first = r.first_motion || !audit_have_prev_;
    const double ref = first ? r.measured[j] : audit_prev_target_[j];
    const double step = std::abs(r.target[j] - ref);
    double& ratio = first ? a.max_jump_ratio : a.max_speed_ratio;
    ratio = std::max(ratio, step / bound);
    if (step > bound + lsb[j]) {
      if (first) {
        jump = true;
        violate(j, "first target jumps from the measured pose by", step, bound);
      } else {
        fast = true;
        violate(j, "step faster than the velocity limit:", step, bound);
      }
    }
  }
  a.outside_limits += outside;
  a.too_fast += fast;
  a.jumps += jump;
  audit_have_prev_ = true;
  audit_prev_target_ = r.target;
}

bool BoardEmulator::WriteLogCsv(const std::string& path) const {
  const std::vector<EmulatorFrame> log = Log();
  std::ofstream out(path);
  if (!out) return false;
  out << "time,cmd,num,servo_on,motion,first_motion,move_time_s";
  for (const char* n : kRealJointNames) out << ",target_" << n << "_rad";
  for (const char* n : kRealJointNames) out << ",measured_" << n << "_rad";
  out << ",faults\n";
  char buf[64];
  for (const EmulatorFrame& r : log) {
    std::snprintf(buf, sizeof(buf), "%.6f,0x%02X,%u", r.t_s, r.cmd, r.num);
    out << buf << ',' << r.servo_on << ',' << r.motion << ',' << r.first_motion << ','
        << 0.01 * r.time_10ms;
    for (double v : r.target) out << ',' << v;
    for (double v : r.measured) out << ',' << v;
    out << ',';
    bool first = true;
    for (int k = 0; k < kFaultKinds; ++k)
      if (r.faults & (1u << k)) {
        out << (first ? "" : "|") << kFaultNames[k];
        first = false;
      }
    out << '\n';
  }
  out.flush();  // a full disk shows only when the buffer goes out
  return static_cast<bool>(out);
}

}  // namespace armlab::link

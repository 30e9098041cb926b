#include "ui/link_panel.h"

#include <imgui.h>

#include <cstdio>
#include <future>

#ifdef ARMLAB_HAVE_LINK
#include "engine/link/link_session.h"
#endif

namespace armlab::ui {

#ifdef ARMLAB_HAVE_LINK

struct LinkPanel::Impl {
  link::LinkSession session;
  // Connect, Enable, Disable, ClearAlarm, StartExecute and Disconnect wait on the link thread
  // (up to seconds): they run here, off the render thread, one at a time.
  std::future<std::string> busy;  // "" on success, else the error
  std::string busy_what;
  template <typename F>
  void Async(const char* what, F f) {
    busy_what = what;
    busy = std::async(std::launch::async, [f] {
      try {
        return f();
      } catch (const std::exception& e) {
        return std::string(e.what());
      }
    });
  }
  char device[256] = "emu";
  char tables[512] = "";
  float rate = 50.f;
  int mode = 0;  // Monitor, Mirror, Execute
  std::string message;
  link::LinkSnapshot snap;
  std::vector<link::LinkSample> drained;
  std::vector<link::LinkEvent> events;
  std::vector<std::string> log;
  SignalHistory history{12, size_t{1} << 14};  // q_desired[6], q_measured[6] at the link rate
  ScopeConfig scope;
  int joint = 0;

  Impl() {
    scope.title = "link: joint";
    scope.unit = "rad";
  }
};

LinkPanel::LinkPanel() : impl_(std::make_unique<Impl>()) {}
LinkPanel::~LinkPanel() {
  if (impl_->busy.valid()) impl_->busy.wait();
  impl_->session.Disconnect();
}
bool LinkPanel::available() const { return true; }
std::string LinkPanel::state() const { return link::ToString(impl_->snap.state); }

bool LinkPanel::Ghost(Eigen::VectorXd* q) const {
  const auto& s = impl_->snap;
  if (s.state == link::LinkState::kDisconnected || s.state == link::LinkState::kHungUp ||
      !s.measured_valid) {
    return false;
  }
  *q = s.q_measured;
  return true;
}

void LinkPanel::Update(const Snapshot& snap) {
  Impl& m = *impl_;
  if (m.busy.valid() && m.busy.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
    const std::string err = m.busy.get();
    m.message = err.empty() ? m.busy_what + ": done" : m.busy_what + ": " + err;
  }
  m.snap = m.session.Snapshot();
  if (m.snap.state == link::LinkState::kEnabled && m.snap.mode == link::LinkMode::kMirror) {
    if (snap.q.size() == 6) m.session.SetDesired(snap.q.head<6>());
  }
  m.drained.clear();
  m.session.DrainSamples(&m.drained);
  for (const auto& s : m.drained) {
    float v[12];
    for (int j = 0; j < 6; ++j) {
      v[j] = static_cast<float>(s.q_desired[j]);
      v[6 + j] = static_cast<float>(s.q_measured[j]);
    }
    if (m.history.end() > m.history.begin() && s.time_s < m.history.Time(m.history.end() - 1)) {
      m.history.Clear();
    }
    m.history.Push(s.time_s, v);
  }
  m.events.clear();
  m.session.DrainEvents(&m.events);
  for (const auto& e : m.events) {
    char buf[512];
    std::snprintf(buf, sizeof buf, "%7.2f s  %s", e.time_s, e.text.c_str());
    m.log.emplace_back(buf);
    if (m.log.size() > 200) m.log.erase(m.log.begin());
  }
}

void LinkPanel::Draw(const Snapshot& snap, const SceneInfo& scene) {
  Impl& m = *impl_;
  const bool busy = m.busy.valid();
  const bool connected =
      m.snap.state != link::LinkState::kDisconnected && m.snap.state != link::LinkState::kHungUp;
  ImGui::BeginDisabled(connected || busy);
  ImGui::InputText("device", m.device, sizeof m.device);
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip("serial port (e.g. /dev/ttyUSB0) or \"emu\" for the emulated robot");
  ImGui::InputText("tables dir", m.tables, sizeof m.tables);
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip("stroke-table CSV directory; empty: built-in linear model");
  ImGui::SliderFloat("link rate", &m.rate, 10.f, 100.f, "%.0f Hz");
  ImGui::EndDisabled();
  if (!connected) {
    ImGui::BeginDisabled(busy);
    const bool clicked = ImGui::Button(busy ? "Connecting..." : "Connect");
    if (on_item_) on_item_("link_connect");
    if (clicked) {
      link::LinkConfig cfg;
      cfg.device = m.device;
      cfg.tables_dir = m.tables;
      cfg.rate_hz = m.rate;
      link::LinkSession* ls = &m.session;
      m.Async("connect", [ls, cfg] {
        ls->Connect(cfg);
        return std::string();
      });
    }
    ImGui::EndDisabled();
    ImGui::SameLine();
    if (ImGui::Button("Emulated robot")) std::snprintf(m.device, sizeof m.device, "emu");
  } else {
    link::LinkSession* ls = &m.session;
    ImGui::BeginDisabled(busy);
    if (ImGui::Button("Disconnect")) {
      m.Async("disconnect", [ls] {
        ls->Disconnect();
        return std::string();
      });
    }
    ImGui::SameLine();
    const bool on = m.snap.servo_on;
    if (ImGui::Button(on ? "Servo off" : "Servo on")) {
      if (on) {
        m.Async("servo off", [ls] {
          ls->Disable();
          return std::string();
        });
      } else {
        m.Async("servo on", [ls] {
          std::string why;
          return ls->Enable(&why) ? std::string() : why;
        });
      }
    }
    ImGui::EndDisabled();
    if (on_item_) on_item_("link_servo");
    const char* modes[] = {"Monitor", "Mirror", "Execute"};
    if (ImGui::Combo("mode", &m.mode, modes, 3)) {
      m.session.SetMode(m.mode == 0   ? link::LinkMode::kMonitor
                        : m.mode == 1 ? link::LinkMode::kMirror
                                      : link::LinkMode::kExecute);
    }
    if (m.mode == 2) {
      if (ImGui::Button("Execute q_d(t)")) {
        auto qd = std::make_shared<const std::vector<Eigen::VectorXd>>(scene.q_d);  // link's
        const double dt = scene.dt;
        m.session.SetTrajectory([qd, dt](double t, link::DhJoints* out) {
          const size_t k = static_cast<size_t>(t / dt);
          if (qd->empty() || k >= qd->size() || (*qd)[k].size() != 6) return false;
          *out = (*qd)[k].head<6>();
          return true;
        });
        m.Async("execute", [ls] {
          std::string why;
          return ls->StartExecute(&why) ? std::string() : why;
        });
      }
    }
    if (m.snap.alarm) {
      ImGui::TextColored(ImVec4(1, 0.35f, 0.3f, 1), "ALARM: %s", m.snap.alarm_reason.c_str());
      if (ImGui::Button("Clear alarm") && !busy) {
        m.Async("clear alarm", [ls] {
          std::string why;
          return ls->ClearAlarm(&why) ? std::string() : why;
        });
      }
    }
  }
  ImGui::Text("state %s  mode %s  servo %s", link::ToString(m.snap.state),
              link::ToString(m.snap.mode), m.snap.servo_on ? "on" : "off");
  if (connected) {
    ImGui::Text("port %s  replies %llu  misses %llu  rtt p99 %.1f ms", m.snap.device.c_str(),
                static_cast<unsigned long long>(m.snap.stats.replies),
                static_cast<unsigned long long>(m.snap.stats.misses), m.snap.stats.rtt_p99_s * 1e3);
  }
  if (!m.message.empty()) ImGui::TextWrapped("%s", m.message.c_str());
  if (m.history.end() > m.history.begin()) {
    int joint1 = m.joint + 1;
    if (ImGui::SliderInt("joint##link", &joint1, 1, 6, "joint %d")) m.joint = joint1 - 1;
    m.scope.series = {{"desired", m.joint, IM_COL32(90, 180, 255, 255), true},
                      {"measured", 6 + m.joint, IM_COL32(255, 170, 60, 255), true}};
    ScopeView v;
    v.t_end = m.history.Time(m.history.end() - 1);
    v.window = 10.0;
    DrawScope("linkscope", m.scope, m.history, v, ImVec2(-1, ImGui::GetFontSize() * 9));
  }
  if (!m.log.empty() && ImGui::TreeNode("events")) {
    for (const auto& l : m.log) ImGui::TextUnformatted(l.c_str());
    ImGui::TreePop();
  }
}

#else  // built without engine/link

struct LinkPanel::Impl {};
LinkPanel::LinkPanel() = default;
LinkPanel::~LinkPanel() = default;
bool LinkPanel::available() const { return false; }
std::string LinkPanel::state() const { return "none"; }
bool LinkPanel::Ghost(Eigen::VectorXd*) const { return false; }
void LinkPanel::Update(const Snapshot&) {}
void LinkPanel::Draw(const Snapshot&, const SceneInfo&) {
  ImGui::TextWrapped("This build has no robot link (engine/link was not built).");
}

#endif

}  // namespace armlab::ui

#include "ui/link_panel.h"

#include <imgui.h>

#include <cstdio>
#include <memory>

namespace armlab::ui {

LinkPanel::LinkPanel() {
  scope_.title = "link: joint";
  scope_.unit = "rad";
}

bool LinkPanel::Ghost(Eigen::VectorXd* q) const {
  if (!channel_ || !view_.connected || !view_.measured_valid) return false;
  *q = view_.q_measured;
  return true;
}

void LinkPanel::Post(LinkCommandType type) {
  LinkCommand c;
  c.type = type;
  channel_->Post(c);
}

void LinkPanel::Update() {
  if (!channel_) return;
  channel_->CopyView(&view_);
  for (const LinkJointSample& s : view_.samples) {
    float v[12];
    for (int j = 0; j < 6; ++j) {
      v[j] = static_cast<float>(s.q_desired[j]);
      v[6 + j] = static_cast<float>(s.q_measured[j]);
    }
    // A new connection starts its clock at 0.
    if (history_.end() > history_.begin() && s.t < history_.Time(history_.end() - 1))
      history_.Clear();
    history_.Push(s.t, v);
  }
  for (const std::string& e : view_.events) {
    log_.push_back(e);
    if (log_.size() > 200) log_.erase(log_.begin());
  }
}

void LinkPanel::Draw(const SceneInfo& scene) {
  if (!channel_) {
    ImGui::TextWrapped("This build has no robot link (engine/link was not built).");
    return;
  }
  const bool busy = view_.busy;
  const bool connected = view_.connected;
  ImGui::BeginDisabled(connected || busy);
  ImGui::InputText("device", device_, sizeof device_);
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip("serial port (e.g. /dev/ttyUSB0) or \"emu\" for the emulated robot");
  ImGui::InputText("tables dir", tables_, sizeof tables_);
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip("stroke-table CSV directory; empty: built-in linear model");
  ImGui::SliderFloat("link rate", &rate_, 10.f, 100.f, "%.0f Hz");
  ImGui::EndDisabled();
  if (!connected) {
    ImGui::BeginDisabled(busy);
    const bool clicked = ImGui::Button(busy ? "Connecting..." : "Connect");
    if (on_item_) on_item_("link_connect");
    if (clicked) {
      LinkCommand c;
      c.type = LinkCommandType::kConnect;
      c.device = device_;
      c.tables_dir = tables_;
      c.rate_hz = rate_;
      channel_->Post(c);
    }
    ImGui::EndDisabled();
    ImGui::SameLine();
    if (ImGui::Button("Emulated robot")) std::snprintf(device_, sizeof device_, "emu");
  } else {
    ImGui::BeginDisabled(busy);
    if (ImGui::Button("Disconnect")) Post(LinkCommandType::kDisconnect);
    ImGui::SameLine();
    const bool on = view_.servo_on;
    if (ImGui::Button(on ? "Servo off" : "Servo on"))
      Post(on ? LinkCommandType::kServoOff : LinkCommandType::kServoOn);
    ImGui::EndDisabled();
    if (on_item_) on_item_("link_servo");
    const char* modes[] = {"Monitor", "Mirror", "Execute"};
    if (ImGui::Combo("mode", &mode_, modes, 3)) {
      LinkCommand c;
      c.type = LinkCommandType::kSetMode;
      c.mode = static_cast<LinkModeChoice>(mode_);
      channel_->Post(c);
    }
    if (mode_ == 2 && ImGui::Button("Execute q_d(t)")) {
      LinkCommand c;
      c.type = LinkCommandType::kExecute;
      c.q_d = std::make_shared<const std::vector<Eigen::VectorXd>>(scene.q_d);
      c.dt = scene.dt;
      channel_->Post(c);
    }
    if (view_.alarm) {
      ImGui::TextColored(ImVec4(1, 0.35f, 0.3f, 1), "ALARM: %s", view_.alarm_reason.c_str());
      if (ImGui::Button("Clear alarm") && !busy) Post(LinkCommandType::kClearAlarm);
    }
  }
  ImGui::Text("state %s  mode %s  servo %s", view_.state.c_str(), view_.mode.c_str(),
              view_.servo_on ? "on" : "off");
  if (connected) {
    ImGui::Text("port %s  replies %llu  misses %llu  rtt p99 %.1f ms", view_.device.c_str(),
                static_cast<unsigned long long>(view_.replies),
                static_cast<unsigned long long>(view_.misses), view_.rtt_p99_s * 1e3);
  }
  if (!view_.message.empty()) ImGui::TextWrapped("%s", view_.message.c_str());
  if (history_.end() > history_.begin()) {
    int joint1 = joint_ + 1;
    if (ImGui::SliderInt("joint##link", &joint1, 1, 6, "joint %d")) joint_ = joint1 - 1;
    scope_.series = {{"desired", joint_, IM_COL32(90, 180, 255, 255), true},
                     {"measured", 6 + joint_, IM_COL32(255, 170, 60, 255), true}};
    ScopeView v;
    v.t_end = history_.Time(history_.end() - 1);
    v.window = 10.0;
    DrawScope("linkscope", scope_, history_, v, ImVec2(-1, ImGui::GetFontSize() * 9));
  }
  if (!log_.empty() && ImGui::TreeNode("events")) {
    for (const auto& l : log_) ImGui::TextUnformatted(l.c_str());
    ImGui::TreePop();
  }
}

}  // namespace armlab::ui

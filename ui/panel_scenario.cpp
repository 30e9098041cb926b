// The Scenario tab (panel_scenario.h): the scenario chooser, recording, screenshot, video.
#include "ui/panel_scenario.h"

#include <algorithm>
#include <filesystem>

#include "ui/lab_ui.h"
#include "ui/panels.h"

namespace armlab::ui {

namespace fs = std::filesystem;

ScenarioPanel::ScenarioPanel(const std::string& scenario_dir, PostFn post,
                             std::function<void(const char*)> on_item)
    : post_(std::move(post)),
      on_item_(std::move(on_item)),
      record_path_("armlab-" + Timestamp() + ".csv"),
      screenshot_path_("armlab-" + Timestamp() + ".png") {
  if (!scenario_dir.empty() && fs::is_directory(scenario_dir)) {
    for (const auto& e : fs::directory_iterator(scenario_dir)) {
      if (e.path().extension() == ".json") files_.push_back(e.path().string());
    }
    std::sort(files_.begin(), files_.end());
  }
}

void ScenarioPanel::Draw(const Snapshot& snap, const SceneInfo& scene, AppRequests* requests) {
  if (snap.loading)
    ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1), "loading scenario (IK of the path)...");
  // Scenario chooser.
  const std::string current =
      scene.scenario_path.empty() ? "(none)" : fs::path(scene.scenario_path).filename().string();
  const bool chooser_open = ImGui::BeginCombo("scenario", current.c_str());
  if (!chooser_open) on_item_("scenario_chooser");
  if (chooser_open) {
    for (const auto& f : files_) {
      const std::string name = fs::path(f).filename().string();
      if (ImGui::Selectable(name.c_str(), f == scene.scenario_path)) {
        post_(CommandType::kLoadScenario, 0, 0, f);
      }
      on_item_(("scenario_file:" + name).c_str());
    }
    ImGui::EndCombo();
  }
  InputString("##scnpath", &input_);
  ImGui::SameLine();
  if (ImGui::Button("Load")) post_(CommandType::kLoadScenario, 0, 0, input_);
  if (!scene.error.empty())
    ImGui::TextColored(ImVec4(1, 0.4f, 0.35f, 1), "%s", scene.error.c_str());
  // Recording and screenshots.
  InputString("##recpath", &record_path_);
  ImGui::SameLine();
  if (ImGui::Button(snap.recording ? "Stop rec" : "Record")) {
    if (snap.recording) {
      post_(CommandType::kStopRecording, 0, 0, "");
    } else {
      post_(CommandType::kStartRecording, 0, 0, record_path_);
    }
  }
  on_item_("record");
  if (snap.recording) {
    ImGui::TextColored(ImVec4(1, 0.35f, 0.3f, 1), "REC %lld rows",
                       static_cast<long long>(snap.recorded_rows));
  }
  InputString("##shotpath", &screenshot_path_);
  ImGui::SameLine();
  if (ImGui::Button("Screenshot")) {
    requests->screenshot = true;
    requests->screenshot_path = screenshot_path_;
  }
  DrawVideoRow(requests);
}

// The window's video: an MP4 at 30 frames per simulated second (a recording at fast-forward
// plays back at real speed), of the whole window or the 3D view alone.
void ScenarioPanel::DrawVideoRow(AppRequests* requests) {
  InputString("##videopath", &video_path_);
  const char* label = video_.recording ? "Stop video" : "Record video";
  SameLineIfFits(ImGui::CalcTextSize(label).x + 2 * ImGui::GetStyle().FramePadding.x);
  if (ImGui::Button(label)) {
    requests->video_toggle = true;
    requests->video_path = video_path_;
    requests->video_view_only = video_view_only_;
  }
  on_item_("record_video");
  SameLineIfFits(LabelledWidth("3D view only", ImGui::GetFrameHeight()));
  ImGui::Checkbox("3D view only", &video_view_only_);
  on_item_("video_view_only");
  if (video_.recording) {
    ImGui::TextColored(ImVec4(1, 0.35f, 0.3f, 1), "VIDEO %lld frames (%.1f s simulated)%s",
                       static_cast<long long>(video_.frames), video_.seconds,
                       video_.backlog > 30 ? ", encoder behind" : "");
    if (video_.repeated > 0)
      ImGui::TextDisabled("%lld repeated (fast-forward)", static_cast<long long>(video_.repeated));
  } else if (!video_.message.empty()) {
    ImGui::TextWrapped("%s", video_.message.c_str());
  }
}

}  // namespace armlab::ui

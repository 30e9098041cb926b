// The Scenario tab: the scenario chooser (the scenarios folder's files, or a path typed), the
// log recording, the screenshot and the window's video. It owns what the tab keeps between
// frames: the paths typed, the video's options and the status the window last reported.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "ui/exchange/snapshot.h"

namespace armlab::ui {

struct AppRequests;

// The window's video as app/gui reports it (shown in the Scenario tab).
struct VideoStatus {
  bool recording = false;
  int64_t frames = 0, repeated = 0, backlog = 0;
  double seconds = 0.0;  // simulated time recorded
  std::string message;   // what the last recording wrote, or why it failed
};

class ScenarioPanel {
 public:
  // Sends a command (type, index, value, path) to the loop (the lab's command queue).
  using PostFn = std::function<void(CommandType, int, double, const std::string&)>;
  // scenario_dir: the chooser's folder (its *.json files, sorted).
  ScenarioPanel(const std::string& scenario_dir, PostFn post,
                std::function<void(const char*)> on_item);
  // Draws the tab's contents; the screenshot and the video are asked of the window in
  // *requests.
  void Draw(const Snapshot& snap, const SceneInfo& scene, AppRequests* requests);
  // A scenario was loaded: its path is the one the Load field shows.
  void OnScenario(const std::string& path) { input_ = path; }
  void SetVideoStatus(const VideoStatus& status) { video_ = status; }
  // The paths the File menu's Record CSV and Screenshot use too.
  const std::string& record_path() const { return record_path_; }
  const std::string& screenshot_path() const { return screenshot_path_; }

 private:
  void DrawVideoRow(AppRequests* requests);

  PostFn post_;
  std::function<void(const char*)> on_item_;  // after a widget worth locating (the widget map)
  std::vector<std::string> files_;            // the chooser's scenarios
  std::string input_, record_path_, screenshot_path_;
  std::string video_path_ = "armlab-video.mp4";
  bool video_view_only_ = false;
  VideoStatus video_;
};

}  // namespace armlab::ui

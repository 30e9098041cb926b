// The window tests' fixture: the real `armlab gui` binary in a real window under Xvfb, driven
// through the X input path with xdotool (mouse clicks, a slider drag, keys), checked in the state
// it writes at exit (--dump-state), in its statistics (--stats) and in its screenshots (pixel
// statistics, stb_image; its implementation is in window_fixture.cpp). Each gui_window_*_test.cpp
// includes it; everything here is in an unnamed namespace, one copy per test file, so each file
// names its tests' suite after a fixture of its own (`class GuiWindowLink : public GuiWindow {};`):
// gtest refuses one suite name over two fixture types.
#pragma once
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <stb_image.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "broken_gui_settings.h"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

inline bool OnPath(const std::string& exe) {
  return std::system(("command -v " + exe + " >/dev/null 2>&1").c_str()) == 0;
}

inline pid_t Spawn(const std::vector<std::string>& args, const std::vector<std::string>& env_extra,
                   const std::string& log, const std::string& cwd = "") {
  std::vector<std::string> env;
  for (char** e = environ; *e; ++e) env.emplace_back(*e);
  for (const auto& e : env_extra) env.push_back(e);
  std::vector<char*> argv, envp;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  for (const auto& e : env) envp.push_back(const_cast<char*>(e.c_str()));
  envp.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  if (!cwd.empty()) posix_spawn_file_actions_addchdir_np(&fa, cwd.c_str());
  pid_t pid = -1;
  if (posix_spawnp(&pid, argv[0], &fa, nullptr, argv.data(), envp.data()) != 0) pid = -1;
  posix_spawn_file_actions_destroy(&fa);
  return pid;
}

// Exit code, or -1 on timeout (the process is then killed).
inline int Wait(pid_t pid, double timeout_s) {
  const auto t0 = std::chrono::steady_clock::now();
  for (;;) {
    int status = 0;
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > timeout_s) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

inline std::string ReadFile(const std::string& p) {
  std::ifstream f(p);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

inline json ReadJson(const std::string& p) {
  const std::string s = ReadFile(p);
  if (s.empty()) return json();
  return json::parse(s, nullptr, false);
}

inline void Sleep(double s) { std::this_thread::sleep_for(std::chrono::duration<double>(s)); }

// A private X server for one test.
class Xvfb {
 public:
  explicit Xvfb(const std::string& screen = "1280x800x24") {
    for (int n = 90 + getpid() % 50; n < 200; ++n) {
      if (fs::exists("/tmp/.X11-unix/X" + std::to_string(n)) ||
          fs::exists("/tmp/.X" + std::to_string(n) + "-lock")) {
        continue;
      }
      display_ = ":" + std::to_string(n);
      pid_ = Spawn({"Xvfb", display_, "-screen", "0", screen, "-nolisten", "tcp"}, {}, "/dev/null");
      for (int i = 0; i < 200 && pid_ > 0; ++i) {
        if (fs::exists("/tmp/.X11-unix/X" + std::to_string(n))) return;
        Sleep(0.025);
      }
      Stop();
    }
  }
  ~Xvfb() { Stop(); }
  bool ok() const { return pid_ > 0; }
  const std::string& display() const { return display_; }
  std::string env() const { return "DISPLAY=" + display_; }
  // Runs a shell command on this display; returns its exit code.
  int Sh(const std::string& cmd) const {
    return std::system(("DISPLAY=" + display_ + " " + cmd).c_str());
  }

 private:
  void Stop() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      Wait(pid_, 5);
      pid_ = -1;
    }
  }
  std::string display_;
  pid_t pid_ = -1;
};

struct Image {
  int w = 0, h = 0;
  std::vector<unsigned char> rgb;
  bool Load(const std::string& p) {
    int n = 0;
    unsigned char* d = stbi_load(p.c_str(), &w, &h, &n, 3);
    if (!d) return false;
    rgb.assign(d, d + static_cast<size_t>(w) * static_cast<size_t>(h) * 3);
    stbi_image_free(d);
    return true;
  }
  // Standard deviation of luminance and the count of "colourful" pixels in a rectangle.
  void Stats(int x0, int y0, int x1, int y1, double* stddev, int* colourful) const {
    double s = 0, s2 = 0;
    int n = 0;
    *colourful = 0;
    for (int y = y0; y < y1; ++y) {
      for (int x = x0; x < x1; ++x) {
        const unsigned char* p =
            &rgb[(static_cast<size_t>(y) * static_cast<size_t>(w) + static_cast<size_t>(x)) * 3];
        const double l = 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
        s += l;
        s2 += l * l;
        ++n;
        const int mx = std::max({p[0], p[1], p[2]}), mn = std::min({p[0], p[1], p[2]});
        if (mx - mn > 60 && mx > 120) ++*colourful;
      }
    }
    const double m = s / std::max(n, 1);
    *stddev = std::sqrt(std::max(0.0, s2 / std::max(n, 1) - m * m));
  }
  // Pixels of a rectangle drawn in `colour` over the background `bg`: on the segment from bg
  // to colour (an anti-aliased line blends the two) at more than 40 % of the colour, within
  // 8 levels of the segment.
  int Trace(const json& rect, const std::array<int, 3>& bg,
            const std::array<int, 3>& colour) const {
    const int x0 = std::max(0, static_cast<int>(rect[0].get<double>()));
    const int y0 = std::max(0, static_cast<int>(rect[1].get<double>()));
    const int x1 = std::min(w, static_cast<int>(rect[2].get<double>()));
    const int y1 = std::min(h, static_cast<int>(rect[3].get<double>()));
    double d[3], dd = 0;
    for (int c = 0; c < 3; ++c) {
      d[c] = colour[static_cast<size_t>(c)] - bg[static_cast<size_t>(c)];
      dd += d[c] * d[c];
    }
    int n = 0;
    for (int y = y0; y < y1; ++y) {
      for (int x = x0; x < x1; ++x) {
        const unsigned char* p =
            &rgb[(static_cast<size_t>(y) * static_cast<size_t>(w) + static_cast<size_t>(x)) * 3];
        double v[3], a = 0;
        for (int c = 0; c < 3; ++c) {
          v[c] = p[c] - bg[static_cast<size_t>(c)];
          a += v[c] * d[c];
        }
        a /= dd;
        if (a < 0.4 || a > 1.1) continue;
        double r2 = 0;
        for (int c = 0; c < 3; ++c) r2 += (v[c] - a * d[c]) * (v[c] - a * d[c]);
        if (r2 < 8.0 * 8.0) ++n;
      }
    }
    return n;
  }
};

// The scopes' background, their Cartesian error colours x, y, z (ui/panel_plots.cpp) and the
// pale shade a pinned run's ghost is drawn in (ui/scope.cpp GhostColor: (c + 300) / 3).
inline const std::array<int, 3> kScopeBg = {20, 22, 27};
inline const std::array<std::array<int, 3>, 3> kAxis = {
    {{235, 80, 70}, {90, 200, 90}, {80, 140, 245}}};
inline std::array<int, 3> Ghost(const std::array<int, 3>& c) {
  return {(c[0] + 300) / 3, (c[1] + 300) / 3, (c[2] + 300) / 3};
}
// Pixels of the live traces and of the ghosts in the Cartesian error scope (scope1).
inline void CartesianTraces(const Image& img, const json& map, int* live, int* ghost) {
  *live = *ghost = 0;
  for (const auto& c : kAxis) {
    *live += img.Trace(map["widgets"]["scope1"], kScopeBg, c);
    *ghost += img.Trace(map["widgets"]["scope1"], kScopeBg, Ghost(c));
  }
}

// A CSV of the recorder (header and rows of numbers).
struct Csv {
  std::vector<std::string> names;
  std::vector<std::vector<double>> rows;
  bool Load(const std::string& path) {
    std::ifstream f(path);
    std::string line;
    if (!std::getline(f, line)) return false;
    std::stringstream hs(line);
    for (std::string n; std::getline(hs, n, ',');) names.push_back(n);
    while (std::getline(f, line)) {
      std::stringstream ls(line);
      std::vector<double> v;
      for (std::string c; std::getline(ls, c, ',');) v.push_back(std::atof(c.c_str()));
      if (v.size() == names.size()) rows.push_back(std::move(v));
    }
    return true;
  }
  int Col(const std::string& name) const {
    const auto it = std::find(names.begin(), names.end(), name);
    return it == names.end() ? -1 : static_cast<int>(it - names.begin());
  }
};

// Widgets of the map that are cut off: visible in their window but not wholly inside its
// content region (vertically only when that window does not scroll) or not inside the window.
inline std::vector<std::string> ClippedWidgets(const json& m) {
  std::vector<std::string> bad;
  const double W = m["display_size"][0].get<double>(), H = m["display_size"][1].get<double>();
  for (const auto& [name, r] : m["widgets"].items()) {
    if (r.size() < 9) continue;  // drawn without a window (none today)
    const double x0 = r[0], y0 = r[1], x1 = r[2], y1 = r[3];
    const double cx0 = r[4], cy0 = r[5], cx1 = r[6], cy1 = r[7];
    const bool scrolls = r[8].get<bool>();
    if (y1 < cy0 || y0 > cy1) continue;  // scrolled out of sight: reachable, not cut
    const bool in_x = x0 >= cx0 - 0.5 && x1 <= cx1 + 0.5 && x0 >= -0.5 && x1 <= W + 0.5;
    const bool in_y =
        scrolls || (y0 >= cy0 - 0.5 && y1 <= cy1 + 0.5 && y0 >= -0.5 && y1 <= H + 0.5);
    if (!in_x || !in_y) bad.push_back(name + " " + r.dump());
  }
  return bad;
}

class GuiWindow : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!OnPath("Xvfb") || !OnPath("xdotool"))
      GTEST_SKIP() << "needs Xvfb and xdotool (scripts/deps.sh)";
    dir_ = fs::temp_directory_path() /
           ("armlab_ui_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    x_ = std::make_unique<Xvfb>(Screen());
    if (!x_->ok()) GTEST_SKIP() << "could not start Xvfb";
  }
  void TearDown() override {
    if (::testing::Test::HasFailure()) {
      std::cerr << "app log:\n" << ReadFile((dir_ / "app.log").string()) << "\n";
    } else if (!dir_.empty() && !std::getenv("ARMLAB_UI_KEEP")) {  // set: keep the screenshots
      fs::remove_all(dir_);
    }
  }
  virtual std::string Screen() const { return "1280x800x24"; }
  pid_t Launch(std::vector<std::string> extra) {
    std::vector<std::string> args = {ARMLAB_EXE, "gui", "--config-dir", (dir_ / "config").string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return Spawn(args, {x_->env(), "LIBGL_ALWAYS_SOFTWARE=1"}, (dir_ / "app.log").string(),
                 dir_.string());
  }
  std::string P(const char* name) const { return (dir_ / name).string(); }
  // F12, and the PNG the window says it wrote (its overlay's message names it), or "".
  std::string Screenshot() {
    const std::string was = ReadJson(P("map.json"))["display"]["screenshot_message"];
    Key("F12");
    const json m = WaitFor(5, [&](const json& j) {
      return j["display"]["screenshot_message"].get<std::string>() != was;
    });
    const std::string msg = m["display"]["screenshot_message"];
    if (msg == was) return "";
    const std::string prefix = "screenshot: ";
    return msg.rfind(prefix, 0) == 0 && fs::exists(msg.substr(prefix.size()))
               ? msg.substr(prefix.size())
               : "";
  }
  // Ctrl+Q, the app's clean exit (code 0 within 40 s), and its state dump d.json into *dump.
  void Quit(pid_t pid, json* dump) {
    x_->Sh("xdotool key ctrl+q");
    ASSERT_EQ(Wait(pid, 40), 0);
    *dump = ReadJson(P("d.json"));
    ASSERT_TRUE(dump->is_object()) << "no state dump";
  }
  // Launches the app (app_), waits for its first widget map (into *m when given) and focuses
  // its window: the start of most window tests (ASSERT_NO_FATAL_FAILURE(Open(...))).
  void Open(std::vector<std::string> extra, json* m = nullptr, double timeout_s = 40) {
    app_ = Launch(std::move(extra));
    ASSERT_GT(app_, 0);
    const json map = WaitMap(timeout_s);
    ASSERT_TRUE(map.is_object()) << "no widget map";
    if (m) *m = map;
    x_->Sh("xdotool windowfocus " + Win() + " 2>/dev/null");
  }
  // Waits for the widget map the app writes (its first frames are drawn).
  json WaitMap(double timeout_s) {
    const auto t0 = std::chrono::steady_clock::now();
    while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() <
           timeout_s) {
      json m = ReadJson(P("map.json"));
      if (m.is_object() && m.contains("widgets") && m.contains("params") &&
          m["t"].get<double>() > 0.05)
        return m;
      Sleep(0.1);
    }
    return json();
  }
  std::string Win() {
    FILE* f = popen(
        ("DISPLAY=" + x_->display() + " xdotool search --name 'armlab - R7F' 2>/dev/null").c_str(),
        "r");
    char buf[64] = {0};
    if (f) {
      if (!fgets(buf, sizeof buf, f)) buf[0] = 0;
      pclose(f);
    }
    std::string s(buf);
    while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
    return s;
  }
  void Click(const json& rect) {
    const int x = static_cast<int>((rect[0].get<double>() + rect[2].get<double>()) / 2);
    const int y = static_cast<int>((rect[1].get<double>() + rect[3].get<double>()) / 2);
    ASSERT_EQ(x_->Sh("xdotool mousemove " + std::to_string(x) + " " + std::to_string(y)), 0);
    Sleep(0.15);
    ASSERT_EQ(x_->Sh("xdotool click 1"), 0);
    Sleep(0.2);
  }
  // Types `path` into the Controller tab's gain-file field and clicks Load gains (Ctrl+A held
  // over a few frames: ImGui polls the keys once a frame).
  void LoadGains(const json& m, const std::string& path) {
    Click(m["widgets"]["gains_path"]);
    x_->Sh("xdotool keydown ctrl keydown a sleep 0.15 keyup a keyup ctrl");
    Sleep(0.1);
    x_->Sh("xdotool type --delay 20 '" + path + "'");
    Sleep(0.3);
    Click(m["widgets"]["load_gains"]);
  }
  // Types `value` into the slider at `rect`: Ctrl+click (its text field), select all, the
  // value, Return held over a frame or two (ImGui 1.86 polls key state once a frame).
  void TypeInto(const json& rect, const std::string& value) {
    const int x = static_cast<int>((rect[0].get<double>() + rect[2].get<double>()) / 2);
    const int y = static_cast<int>((rect[1].get<double>() + rect[3].get<double>()) / 2);
    x_->Sh("xdotool mousemove " + std::to_string(x) + " " + std::to_string(y));
    Sleep(0.2);
    x_->Sh("xdotool keydown ctrl click 1 keyup ctrl");
    Sleep(0.3);
    x_->Sh("xdotool key ctrl+a");
    Sleep(0.1);
    x_->Sh("xdotool type " + value);
    Sleep(0.1);
    x_->Sh("xdotool keydown Return sleep 0.15 keyup Return");
    Sleep(0.3);
  }
  // Polls the widget map until `ok` holds for it (or the timeout); returns the last map read.
  template <typename F>
  json WaitFor(double timeout_s, F ok) {
    const auto t0 = std::chrono::steady_clock::now();
    json m;
    while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() <
           timeout_s) {
      m = ReadJson(P("map.json"));
      if (m.is_object() && m.contains("display") && ok(m)) return m;
      Sleep(0.1);
    }
    return m;
  }
  // A key with the pointer over the 3D view, where no widget takes it.
  void Key(const std::string& key) {
    x_->Sh("xdotool mousemove 800 200");
    Sleep(0.1);
    ASSERT_EQ(x_->Sh("xdotool key " + key), 0);
  }
  // Every gain of a gain-set file (its JSON) is what the controller runs: the map's acknowledged
  // values (polled), then after Ctrl+Q the state dump's (--dump-state d.json).
  void ExpectControllerRuns(const json& set, pid_t pid) {
    auto all = [&set](const json& j) {
      for (const auto& [name, value] : set["gains"].items()) {
        if (!j["params"].contains(name) ||
            j["params"][name][0].get<double>() != value.get<double>())
          return false;
      }
      return true;
    };
    const json m = WaitFor(10, all);
    EXPECT_TRUE(all(m)) << "shown: " << m["params"].dump() << "\nfile: " << set.dump();
    x_->Sh("xdotool mousemove 800 200");
    Sleep(0.3);
    x_->Sh("xdotool key ctrl+q");
    ASSERT_EQ(Wait(pid, 40), 0);
    const json d = ReadJson(P("d.json"));
    ASSERT_TRUE(d.is_object());
    EXPECT_EQ(d["controller"], set["controller"]);
    for (const auto& [name, value] : set["gains"].items()) {
      EXPECT_EQ(d["gains"][name].get<double>(), value.get<double>()) << name;
    }
  }
  fs::path dir_;
  std::unique_ptr<Xvfb> x_;
  pid_t app_ = -1;  // the app Open() launched
};

inline const std::string kSpiral =
    std::string(ARMLAB_SOURCE_DIR) + "/assets/scenarios/paper_spiral.json";

}  // namespace

// `armlab lesson NAME --out DIR`: one guided experiment (app/lab/lessons.h) headless: its A/B
// pair run back to back, both runs as `armlab run` writes them, a comparison table and overlay
// SVGs. `armlab lesson --list` names them. Exit 0 (a diverging arm is a lesson's result).
// The files land atomically in a locked folder (app/lab/output_dir.h); SIGINT / SIGTERM
// write the runs that exist, marked interrupted (exit 1).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "app/command.h"
#include "app/lab/lessons.h"
#include "app/lab/output_dir.h"
#include "app/lab/report.h"
#include "app/lesson_video.h"
#include "app/stop_signal.h"

namespace armlab::app {
namespace {

struct LessonOptions {
  std::string name, out, scenario, video;
  std::vector<std::string> sets;
  bool list = false;
};

std::string Known() {
  std::string s;
  for (const auto& l : sim::Lessons()) s += (s.empty() ? "" : ", ") + l.name;
  return s + ", " + sim::kBandwidthLesson;
}

int Lesson(const LessonOptions& o) {
  CatchStopSignals();
  if (o.list) {
    for (const auto& l : sim::Lessons()) {
      std::cout << l.name << "\t" << l.title << "\n";
    }
    std::cout << sim::kBandwidthLesson << "\t" << sim::kBandwidthLessonTitle << "\n";
    return 0;
  }
  if (o.name == sim::kBandwidthLesson) {  // frequency domain: not an A/B pair of runs
    if (o.out.empty()) throw InputError("lesson: --out DIR is required");
    const std::string scenario =
        o.scenario.empty() ? AssetPath("scenarios/paper_spiral.json") : o.scenario;
    sim::OutputDir out(o.out);
    sim::BandwidthLessonResult r;
    try {
      r = sim::RunBandwidthLesson(scenario, o.sets, out.staging(), StopFlag());
    } catch (const sim::Interrupted& e) {  // what exists (on/ when it finished), marked
      const std::string note = "interrupted by " + StopSignalName() + " (" + e.what() + ")";
      sim::WriteTextFile(out.staging() + "/README.md",
                         "# " + std::string(sim::kBandwidthLessonTitle) + " (" + note +
                             ")\n\nNo table: the lesson compares two whole measurements. " +
                             (std::filesystem::exists(out.staging() + "/on")
                                  ? "on/ holds the observer-on measurement, which finished.\n"
                                  : "Neither measurement finished.\n"));
      out.Commit(sim::LessonOutputNames(), "README.md");
      throw RunFailure("lesson " + std::string(sim::kBandwidthLesson) + ": " + note +
                       "; wrote what exists in " + o.out);
    }
    out.Commit(sim::LessonOutputNames(), "README.md");
    std::cout << sim::kBandwidthLessonTitle << "\n\n"
              << r.table << "\nwrote " << o.out << "/on, " << o.out
              << "/off, bode_overlay.svg, table.md, table.csv, README.md\n";
    return 0;
  }
  if (o.name.empty()) throw InputError("lesson: name a lesson (" + Known() + ") or --list");
  const sim::Lesson* lesson = sim::FindLesson(o.name);
  if (!lesson) throw InputError("lesson: unknown lesson '" + o.name + "' (known: " + Known() + ")");
  if (!o.video.empty()) {  // the window runs the lesson's own scenario, as its menu does
    if (!o.scenario.empty() || !o.sets.empty())
      throw InputError(
          "lesson: --video records the lesson as the window runs it (its own "
          "scenario): --scenario and --set do not apply to it");
    if (o.out.empty()) return RecordLessonVideo(o.name, o.video);
  }
  if (o.out.empty()) throw InputError("lesson: --out DIR is required");
  const std::string scenario = o.scenario.empty() ? AssetPath(lesson->scenario) : o.scenario;
  // Both arms' scenarios checked, then the folder locked, then the work; the files land at
  // the end (app/lab/output_dir.h), an earlier lesson's files in the folder replaced.
  sim::LessonScenario(*lesson, scenario, false, o.sets);
  sim::LessonScenario(*lesson, scenario, true, o.sets);
  sim::OutputDir out(o.out);
  const sim::LessonResult r = sim::RunLesson(*lesson, scenario, o.sets, StopFlag());
  const auto name_of = [&](const std::string& path) {
    return o.out + "/" + std::filesystem::path(path).filename().string();
  };
  if (StopRequested()) {
    const std::string note = "interrupted by " + StopSignalName();
    sim::WriteInterruptedLesson(*lesson, r, out.staging(), note);
    out.Commit(sim::LessonOutputNames(), "README.md");
    throw RunFailure("lesson " + lesson->name + ": " + note + "; wrote what exists in " + o.out);
  }
  const auto files = sim::WriteLessonOutputs(*lesson, r, out.staging());
  out.Commit(sim::LessonOutputNames(), "README.md");
  std::cout << lesson->title << "\n" << lesson->caption << "\n\n";
  for (const auto& m : sim::LessonTable(*lesson, r)) {
    if (m.name == "rms_x" || m.name == "rms_y" || m.name == "rms_z" || m.name == "max_error" ||
        m.name == "peak_torque" || m.name == "chatter" || m.name == "ndo_error_rms_max" ||
        m.name.rfind("window_", 0) == 0) {
      std::printf("  %-18s A %-10s B %-10s B/A %s\n", m.name.c_str(), sim::Fmt(m.a).c_str(),
                  sim::Fmt(m.b).c_str(), std::isfinite(m.ratio) ? sim::Fmt(m.ratio).c_str() : "-");
    }
  }
  for (const auto* s : {r.a.get(), r.b.get()}) {
    if (s->status() == sim::Session::Status::kDiverged) {
      std::cout << "  " << (s == r.a.get() ? "A" : "B") << ": " << s->message() << "\n";
    }
  }
  std::cout << "wrote " << o.out << "/A, " << o.out << "/B";
  for (const auto& f : files) std::cout << ", " << name_of(f);
  std::cout << "\n";
  if (!o.video.empty()) return RecordLessonVideo(o.name, o.video);
  return 0;
}

Registrar reg([](CLI::App& root) {
  auto o = std::make_shared<LessonOptions>();
  auto* sub = root.add_subcommand(
      "lesson", "Run a guided experiment: its A/B pair, both runs, a table and overlay plots");
  sub->add_option("name", o->name, "lesson name (see --list)");
  sub->add_flag("--list", o->list, "list the lessons");
  sub->add_option("--out", o->out, "output directory");
  sub->add_option("--scenario", o->scenario, "scenario JSON instead of the lesson's own");
  sub->add_option("--video", o->video,
                  "record the lesson's two runs as the window shows them (caption included) to "
                  "an MP4, under Xvfb where there is no display (--out optional then)");
  sub->add_option("--set", o->sets, "override a scenario field for both runs, key.path=value")
      ->take_all();
  AddMaxWorkOption(sub, &o->sets);
  sub->callback([o] { SetExitCode(Lesson(*o)); });
});

}  // namespace
}  // namespace armlab::app

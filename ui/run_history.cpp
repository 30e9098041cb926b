#include "ui/run_history.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

namespace armlab::ui {

namespace {

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

void Diff(const char* prefix, const Named& before, const Named& after,
          std::vector<std::string>* out) {
  for (const auto& [name, v] : after) {
    const double* old = nullptr;
    for (const auto& [n0, v0] : before) {
      if (n0 == name) old = &v0;
    }
    if (!old) {
      out->push_back(prefix + name + " = " + Num(v));
    } else if (!(*old == v) && !(std::isnan(*old) && std::isnan(v))) {
      out->push_back(prefix + name + " " + Num(*old) + " -> " + Num(v));
    }
  }
}

size_t PowerOfTwoAtLeast(size_t n) {
  size_t c = SignalHistory::kBlock2;
  while (c < n) c <<= 1;
  return c;
}

}  // namespace

const RunEvent* MatchingEvent(const std::vector<RunEvent>& events, const RunEvent& e) {
  const RunEvent* best = nullptr;
  for (const RunEvent& x : events) {
    if (x.kind != e.kind || std::fabs(x.t - e.t) > 0.05) continue;
    if (!best || std::fabs(x.t - e.t) < std::fabs(best->t - e.t)) best = &x;
  }
  return best;
}

const char* Compare(double value, double reference) {
  const double v = std::isnan(value) ? HUGE_VAL : value;
  const double r = std::isnan(reference) ? HUGE_VAL : reference;
  if (v == r) return "same";
  return v < r ? "better" : "worse";
}

std::vector<std::string> Changes(const RunDescription& before, const RunDescription& after) {
  std::vector<std::string> out;
  if (before.scenario != after.scenario) out.push_back("scenario " + after.scenario);
  if (before.controller != after.controller) {
    out.push_back("controller " + before.controller + " -> " + after.controller);
  } else {
    Diff("", before.gains, after.gains, &out);  // another controller: other gains
  }
  Diff("", before.settings, after.settings, &out);
  return out;
}

const KeptRun* RunHistory::Keep(const RunDescription& d, const std::vector<std::string>& channels,
                                const SignalHistory& live, size_t i0, size_t i1) {
  i0 = std::max(i0, live.begin());
  i1 = std::min(i1, live.end());
  if (i1 <= i0) return nullptr;
  KeptRun run;
  run.id = next_id_++;
  run.d = d;
  if (!runs_.empty()) {
    run.changes = Changes(runs_.back().d, d);
  }
  run.channels = channels;
  const int n = live.channels();
  run.trace = std::make_unique<SignalHistory>(n, PowerOfTwoAtLeast(i1 - i0));
  std::vector<float> v(static_cast<size_t>(n));
  for (size_t i = i0; i < i1; ++i) {
    for (int c = 0; c < n; ++c) v[static_cast<size_t>(c)] = live.Value(c, i);
    run.trace->Push(live.Time(i), v.data());
  }
  runs_.push_back(std::move(run));
  auto spared = [this](int id) {
    return id == pinned_ || std::find(held_.begin(), held_.end(), id) != held_.end();
  };
  while (runs_.size() > keep_ + held_.size()) {
    auto victim = runs_.begin();
    while (victim != runs_.end() && spared(victim->id)) ++victim;
    if (victim == runs_.end()) break;
    runs_.erase(victim);
  }
  return &runs_.back();
}

const KeptRun* RunHistory::Find(int id) const {
  for (const auto& r : runs_) {
    if (r.id == id) return &r;
  }
  return nullptr;
}

KeptRun* RunHistory::FindLoopRun(uint64_t loop_run) {
  for (auto& r : runs_) {
    if (loop_run != 0 && r.d.loop_run == loop_run) return &r;
  }
  return nullptr;
}

int RunHistory::GhostChannel(const std::string& name) const {
  const KeptRun* p = pinned();
  if (!p) return -1;
  for (size_t i = 0; i < p->channels.size(); ++i) {
    if (p->channels[i] == name) return static_cast<int>(i);
  }
  return -1;
}

bool RunHistory::Export(int id, const std::string& dir, std::string* error) const {
  const KeptRun* r = Find(id);
  if (!r) {
    if (error) *error = "no kept run #" + std::to_string(id);
    return false;
  }
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  const std::string csv = dir + "/log.csv", json = dir + "/metrics.json";
  {
    std::FILE* f = std::fopen(csv.c_str(), "w");
    if (!f) {
      if (error) *error = "cannot write " + csv;
      return false;
    }
    std::fputs("time", f);
    for (const auto& c : r->channels) std::fprintf(f, ",%s", c.c_str());
    std::fputc('\n', f);
    const SignalHistory& h = *r->trace;
    for (size_t i = h.begin(); i < h.end(); ++i) {
      std::fprintf(f, "%.10g", h.Time(i));
      for (int c = 0; c < h.channels(); ++c) {
        std::fprintf(f, ",%.8g", static_cast<double>(h.Value(c, i)));
      }
      std::fputc('\n', f);
    }
    if (std::fclose(f) != 0) {
      if (error) *error = "cannot write " + csv;
      return false;
    }
  }
  nlohmann::ordered_json m;
  m["scenario"] = r->d.scenario;
  m["controller"] = r->d.controller;
  m["status"] = r->d.status;
  for (const auto& [name, v] : r->d.metrics) m[name] = v;
  for (const auto& [name, v] : r->d.gains) m["gains"][name] = v;
  for (const auto& [name, v] : r->d.settings) m["settings"][name] = v;
  m["events"] = nlohmann::ordered_json::array();  // as metrics.json's (NaN: null)
  for (const RunEvent& e : r->d.events) {
    nlohmann::ordered_json j;
    j["kind"] = e.kind;
    j["t_s"] = e.t;
    for (const auto& [name, v] : e.figures)
      j[name] = std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json();
    m["events"].push_back(j);
  }
  std::ofstream f(json);
  f << m.dump(2) << "\n";
  if (!f) {
    if (error) *error = "cannot write " + json;
    return false;
  }
  return true;
}

}  // namespace armlab::ui

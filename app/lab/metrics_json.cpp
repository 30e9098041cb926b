// metrics.json of a run: the session's figures, the reference's IK residuals, the learning
// block and the earlier passes, with units.
#include <nlohmann/json.hpp>

#include "app/lab/metrics.h"
#include "app/lab/session.h"

namespace armlab::sim {

std::string MetricsJson(const Session& s) {
  nlohmann::ordered_json j;
  const Metrics& m = s.metrics();
  j["scenario"] = s.scenario().name;
  j["controller"] = s.controller_name();
  j["status"] = s.status() == Session::Status::kDiverged   ? "diverged"
                : s.status() == Session::Status::kFinished ? "finished"
                                                           : "running";
  if (m.diverged) j["message"] = m.message;
  j["ticks"] = m.ticks;
  for (const auto& [name, value] : m.Named()) j[name] = value;
  j["joint_rms_rad"] =
      std::vector<double>(m.joint_rms_rad.data(), m.joint_rms_rad.data() + m.joint_rms_rad.size());
  j["peak_torque_Nm"] = std::vector<double>(m.peak_torque_Nm.data(),
                                            m.peak_torque_Nm.data() + m.peak_torque_Nm.size());
  j["ndo_error_rms_Nm"] = std::vector<double>(
      m.ndo_error_rms_Nm.data(), m.ndo_error_rms_Nm.data() + m.ndo_error_rms_Nm.size());
  j["rho_lumped_rms_Nm"] = std::vector<double>(
      m.rho_lumped_rms_Nm.data(), m.rho_lumped_rms_Nm.data() + m.rho_lumped_rms_Nm.size());
  j["ik_max_position_error_m"] = s.reference().ik_max_position_error_m;
  j["ik_max_rotation_error_rad"] = s.reference().ik_max_rotation_error_rad;
  j["ik_time_s"] = s.reference().ik_time_s;
  j["reference_outside_limits_rad"] = s.reference().outside_limits_rad;
  if (!s.learning().windows.empty() && s.controller_name() == "rbf_ndo") {
    j["learning"] = nlohmann::ordered_json::parse(LearningJsonText(s.learning()));
  }
  if (!s.passes().empty()) {
    // Earlier passes of the task (armlab run --passes N); the figures above are the last one.
    auto& arr = j["passes"] = nlohmann::ordered_json::array();
    auto add = [&](const Metrics& pm, const Learning& pl) {
      nlohmann::ordered_json p;
      for (const auto& [name, value] : pm.Named()) p[name] = value;
      if (!pl.windows.empty()) p["learning"] = nlohmann::ordered_json::parse(LearningJsonText(pl));
      arr.push_back(p);
    };
    for (const auto& p : s.passes()) add(p.metrics, p.learning);
    add(s.metrics(), s.learning());
  }
  {
    // Per disturbance event (events.h); the last one's figures as they stand at the end.
    EventTracker tracker = s.event_tracker();
    tracker.Refresh();
    j["events"] = nlohmann::ordered_json::parse(EventsJson(tracker.events(), tracker.settings()));
    const EventSettings& es = s.scenario().events;
    j["events_settings"] = {{"band_fraction", es.band_fraction},
                            {"band_floor_m", es.band_floor_m},
                            {"window_s", es.window_s},
                            {"baseline_s", es.baseline_s},
                            {"deviation", "|| e_p - mean e_p over baseline_s before the event ||"}};
  }
  for (const auto& [name, unit] : Metrics::Units()) j["units"][name] = unit;
  // A name or path that is not UTF-8 (a file name's bytes) is written with U+FFFD, never an
  // exception that would lose the run at its last step.
  // Appended in place: an hour's metrics.json is 1.2 MB of learning windows, not copied again.
  std::string text = j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
  text += '\n';
  return text;
}

}  // namespace armlab::sim

// Broken gui.json texts (issue 25 item 1): each with a part of the field name the window must
// name when it resets that field. Shared by the parser's unit test and the window test, which
// starts the GUI with each. Written by the tests; no file of them is committed.
#pragma once

#include <string>
#include <vector>

namespace armlab::test {

struct BrokenSettings {
  const char* name;
  std::string text;
  const char* field;  // what the message must name
};

inline std::vector<BrokenSettings> BrokenGuiSettings() {
  std::string deep;
  for (int i = 0; i < 200; ++i) deep += "[";
  for (int i = 0; i < 200; ++i) deep += "]";
  return {
      {"range_huge_equal", R"({"scopes":[{"autoscale":false,"min":1e308,"max":1e308}]})",
       "scopes[0]"},
      {"range_reversed", R"({"scopes":[{"autoscale":false,"min":1e38,"max":-1e38}]})", "scopes[0]"},
      {"range_equal", R"({"scopes":[{"autoscale":false,"min":2,"max":2}]})", "scopes[0]"},
      {"range_text", R"({"scopes":[{"autoscale":false,"min":"a","max":1}]})", "scopes[0].min"},
      {"range_half", R"({"scopes":[{"autoscale":false,"max":1}]})", "scopes[0]"},
      {"truncated", R"({"plot_window_s": )", "not valid JSON"},
      {"empty", "", "not valid JSON"},
      {"array_top", "[1, 2]", "expected an object"},
      {"null_top", "null", "expected an object"},
      {"string_top", R"("gui")", "expected an object"},
      {"window_text", R"({"plot_window_s": "ten"})", "plot_window_s"},
      {"window_negative", R"({"plot_window_s": -5})", "plot_window_s"},
      {"window_huge", R"({"plot_window_s": 1e300})", "plot_window_s"},
      {"number_overflow", R"({"plot_window_s": 1e309})", "not valid JSON"},
      {"columns_zero", R"({"plot_columns": 0})", "plot_columns"},
      {"columns_fraction", R"({"plot_columns": 2.5})", "plot_columns"},
      {"columns_huge", R"({"plot_columns": 1e20})", "plot_columns"},
      {"joint_negative", R"({"scope_joint": -1})", "scope_joint"},
      {"scopes_object", R"({"scopes": {"a": 1}})", "scopes"},
      {"scopes_numbers", R"({"scopes": [1, 2, 3]})", "scopes[0]"},
      {"visible_text", R"({"scopes": [{"visible": "yes"}]})", "scopes[0].visible"},
      {"visible_numbers", R"({"scopes": [{"visible": [1, 0]}]})", "scopes[0].visible[0]"},
      {"vsync_text", R"({"vsync": "no"})", "vsync"},
      {"fps_low", R"({"fps_cap": 1})", "fps_cap"},
      {"fps_huge", R"({"fps_cap": 100000})", "fps_cap"},
      {"rtf_zero", R"({"rtf": 0})", "rtf"},
      {"rtf_negative", R"({"rtf": -1})", "rtf"},
      {"scale_huge", R"({"ui_scale": 100})", "ui_scale"},
      {"scale_zero", R"({"ui_scale": 0})", "ui_scale"},
      {"share_huge", R"({"plots_share": 5})", "plots_share"},
      {"controls_negative", R"({"controls_width": -1e9})", "controls_width"},
      {"window_short", R"({"window": [0, 0]})", "window"},
      {"window_size_huge", R"({"window": [0, 0, 99999999, 800]})", "window[2]"},
      {"window_string", R"({"window": "big"})", "window"},
      {"gains_array", R"({"gains": [1, 2]})", "gains"},
      {"gain_text", R"({"gains": {"rbf_ndo": {"kv": "fast"}}})", "gains.rbf_ndo.kv"},
      {"gain_set_number", R"({"gains": {"rbf_ndo": 5}})", "gains.rbf_ndo"},
      {"camera_distance_zero", R"({"camera": {"distance": 0}})", "camera.distance"},
      {"camera_elevation_huge", R"({"camera": {"elevation": 100}})", "camera.elevation"},
      {"camera_array", R"({"camera": [1]})", "camera"},
      {"scenario_number", R"({"last_scenario": 5})", "last_scenario"},
      {"scenario_newline", R"({"last_scenario": "a\nb.json"})", "last_scenario"},
      {"unknown_field", R"({"plot_windows": 10})", "plot_windows"},
      {"deep_nesting", deep, "nested deeper"},
      {"nul_byte", std::string("{\"vsync\": true}\0{", 17), "NUL"},
      {"bad_utf8", "{\"last_scenario\": \"\xff\xfe.json\"}", "not valid JSON"},
  };
}

}  // namespace armlab::test

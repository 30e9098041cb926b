# armlab_ui: ImGui panels, scopes, 3D viewport. Reads snapshots and link views, writes settings
# and commands (ui/exchange); never includes Bullet, never opens a device, a window or a thread
# (app/ does: the layer_rules test checks it).
add_library(armlab_ui
  gain_offer_popup.cpp
  gui_config.cpp
  gui_settings.cpp
  input.cpp
  lab_ui.cpp
  link_panel.cpp
  panel_controller.cpp
  panel_disturbances.cpp
  panel_frequency.cpp
  panel_help.cpp
  panel_metrics.cpp
  panel_plots.cpp
  panel_runs.cpp
  panel_scenario.cpp
  panel_timeline.cpp
  panel_simulation.cpp
  panel_tune.cpp
  run_history.cpp
  scope.cpp
  view_panel.cpp
  viewport.cpp
  widgets.cpp
)
armlab_publish(armlab_ui ui)
target_link_libraries(armlab_ui PUBLIC armlab_exchange armlab_model PkgConfig::IMGUI OpenGL::GL
                                PRIVATE nlohmann_json::nlohmann_json)
armlab_warnings(armlab_ui)

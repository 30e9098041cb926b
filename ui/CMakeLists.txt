# armlab_ui: ImGui panels, scopes, 3D viewport. Reads snapshots and link views, writes settings
# and commands; never includes Bullet, never opens a device, a window or a thread (app/ does:
# tests/ui/ui_rules_test.cmake checks it).
file(GLOB ARMLAB_UI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(ARMLAB_UI_SOURCES)
  add_library(armlab_ui ${ARMLAB_UI_SOURCES})
  target_link_libraries(armlab_ui PUBLIC armlab_model PkgConfig::IMGUI OpenGL::GL
                                  PRIVATE nlohmann_json::nlohmann_json)
  armlab_warnings(armlab_ui)
endif()

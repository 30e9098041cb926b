# armlab_ui: ImGui panels, scopes, 3D viewport. Reads snapshots, writes settings; never
# includes Bullet and never opens a window (app/ does).
file(GLOB ARMLAB_UI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(ARMLAB_UI_SOURCES)
  add_library(armlab_ui ${ARMLAB_UI_SOURCES})
  target_link_libraries(armlab_ui PUBLIC armlab_model PkgConfig::IMGUI OpenGL::GL
                                  PRIVATE nlohmann_json::nlohmann_json)
  if(TARGET armlab_control)
    target_link_libraries(armlab_ui PUBLIC armlab_control)
  endif()
  # The robot-link panel needs engine/link (built by its own CMakeLists when present).
  if(TARGET armlab_link)
    target_link_libraries(armlab_ui PRIVATE armlab_link)
    target_compile_definitions(armlab_ui PRIVATE ARMLAB_HAVE_LINK=1)
  endif()
  armlab_warnings(armlab_ui)
endif()

# armlab_ui: ImGui panels, scopes, 3D viewport. Reads snapshots, writes settings; never
# includes Bullet and never opens a window (app/ does).
file(GLOB ARMLAB_UI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(ARMLAB_UI_SOURCES)
  add_library(armlab_ui ${ARMLAB_UI_SOURCES})
  target_link_libraries(armlab_ui PUBLIC armlab_model PkgConfig::IMGUI OpenGL::GL)
  if(TARGET armlab_control)
    target_link_libraries(armlab_ui PUBLIC armlab_control)
  endif()
  armlab_warnings(armlab_ui)
endif()

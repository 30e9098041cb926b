# The GUI entry point (`armlab gui`): window, ImGui backends, render loop and loop thread.
# Added to the `armlab` executable when the UI library and the session library exist.
if(ARMLAB_BUILD_GUI AND TARGET armlab_ui AND TARGET armlab_sim)
  target_sources(armlab PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/gui_app.cpp
                                ${CMAKE_CURRENT_SOURCE_DIR}/sim_loop.cpp)
  target_include_directories(armlab SYSTEM PRIVATE /usr/include/stb)
  target_compile_definitions(armlab PRIVATE ARMLAB_GUI_APP=1)
endif()

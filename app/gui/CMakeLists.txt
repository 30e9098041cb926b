# The GUI's loop threads without the window: the simulation loop (sim_loop), the robot
# link's loop (link_loop) and the background gain tuning (tune_worker). A library of their own so that the tests drive them headless
# (tests/loops, also under ThreadSanitizer) and the GUI links them.
if(TARGET armlab_sim AND TARGET armlab_link)
  add_library(armlab_loops STATIC ${CMAKE_CURRENT_SOURCE_DIR}/sim_loop.cpp
                                  ${CMAKE_CURRENT_SOURCE_DIR}/link_loop.cpp
                                  ${CMAKE_CURRENT_SOURCE_DIR}/tune_worker.cpp)
  target_include_directories(armlab_loops PUBLIC ${ARMLAB_SOURCE_DIR})
  target_link_libraries(armlab_loops PUBLIC armlab_sim armlab_link armlab_model Threads::Threads
                                     PRIVATE armlab_rt armlab_control nlohmann_json::nlohmann_json)
  armlab_warnings(armlab_loops)
endif()

# The GUI entry point (`armlab gui`): window, ImGui backends and the render loop.
# Added to the `armlab` executable when the UI library and the loops exist.
if(ARMLAB_BUILD_GUI AND TARGET armlab_ui AND TARGET armlab_loops)
  target_sources(armlab PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/gui_app.cpp)
  target_link_libraries(armlab PRIVATE armlab_loops)
  target_include_directories(armlab SYSTEM PRIVATE /usr/include/stb)
  target_compile_definitions(armlab PRIVATE ARMLAB_GUI_APP=1)
endif()

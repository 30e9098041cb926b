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

# The GUI's executable, `armlab-gui` (what `armlab gui` runs): the same main and CLI as
# `armlab` with the gui subcommand only, the window, the ImGui backends and the render loop.
# Built with `armlab` (a dependency of it), next to it in the same directory.
if(ARMLAB_BUILD_GUI AND TARGET armlab_ui AND TARGET armlab_loops)
  set(app ${CMAKE_CURRENT_SOURCE_DIR}/..)
  add_executable(armlab-gui ${app}/main.cpp ${app}/command.cpp ${app}/cmd_gui.cpp
                            ${CMAKE_CURRENT_SOURCE_DIR}/gui_app.cpp)
  target_link_libraries(armlab-gui PRIVATE armlab_loops armlab_ui armlab_sim armlab_model
                                           CLI11::CLI11 nlohmann_json::nlohmann_json
                                           Threads::Threads PkgConfig::GLFW PkgConfig::IMGUI
                                           OpenGL::GL)
  target_include_directories(armlab-gui SYSTEM PRIVATE /usr/include/stb)
  target_compile_definitions(armlab-gui PRIVATE ARMLAB_GUI_APP=1
                                                ARMLAB_SOURCE_DIR="${ARMLAB_SOURCE_DIR}")
  armlab_warnings(armlab-gui)
  set_target_properties(armlab-gui PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                                              ${CMAKE_CURRENT_BINARY_DIR}/..)
  target_compile_definitions(armlab PRIVATE ARMLAB_GUI_EXECUTABLE="armlab-gui")
  add_dependencies(armlab armlab-gui)
endif()

# The GUI's executable, `armlab-gui` (what `armlab gui` runs): the same main and CLI as
# `armlab` with the gui subcommand only, the window, the ImGui backends and the render loop.
# Built with `armlab` (a dependency of it), next to it in the same directory.
add_executable(armlab-gui ../main.cpp cmd_gui.cpp gui_app.cpp video_recorder.cpp)
target_link_libraries(armlab-gui PRIVATE armlab_cli armlab_loops armlab_ui armlab_lab armlab_model
                                         nlohmann_json::nlohmann_json Threads::Threads
                                         PkgConfig::GLFW PkgConfig::IMGUI OpenGL::GL)
target_include_directories(armlab-gui SYSTEM PRIVATE /usr/include/stb)
target_compile_definitions(armlab-gui PRIVATE ARMLAB_GUI_APP=1
                                              ARMLAB_SOURCE_DIR="${ARMLAB_SOURCE_DIR}")
armlab_warnings(armlab-gui)
set_target_properties(armlab-gui PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/..)
target_compile_definitions(armlab PRIVATE ARMLAB_GUI_EXECUTABLE="armlab-gui")
add_dependencies(armlab armlab-gui)

# app/: the top layer. lab/ (armlab_lab) composes the engine and the controllers into
# experiments; loops/ (armlab_loops) runs them on threads for the window; the executables:
#
# `armlab`, one executable with subcommands. Each app/cmd_*.cpp registers its own subcommand
# (see command.h) and is listed here. It links no window library: `armlab gui` replaces the
# process by `armlab-gui` (app/gui/CMakeLists.txt), the same CLI with only the gui subcommand,
# which links GLFW, OpenGL and Dear ImGui. A headless run so starts without loading and
# relocating the ten window-system libraries (exec, the dynamic loader and their page faults:
# ~4 ms of every process on this machine, bench RunProcess).
add_subdirectory(lab)
add_subdirectory(loops)

add_library(armlab_cli STATIC command.cpp)  # the subcommand registry, shared by both executables
armlab_publish(armlab_cli app)
target_link_libraries(armlab_cli PUBLIC CLI11::CLI11)
target_compile_definitions(armlab_cli PRIVATE ARMLAB_SOURCE_DIR="${ARMLAB_SOURCE_DIR}")
armlab_warnings(armlab_cli)

add_executable(armlab
  main.cpp
  stop_signal.cpp
  study_runner.cpp
  study_workers.cpp
  cmd_compare.cpp
  cmd_emu.cpp
  cmd_fit_r7.cpp
  cmd_freqresp.cpp
  cmd_ik.cpp
  cmd_info.cpp
  cmd_lesson.cpp
  lesson_video.cpp
  cmd_link.cpp
  cmd_reproduce.cpp
  cmd_run.cpp
  cmd_sim.cpp
  cmd_sweep.cpp
  cmd_tune.cpp
  gui/cmd_gui.cpp  # checks the options, then execs armlab-gui
)
target_link_libraries(armlab PRIVATE armlab_cli armlab_lab armlab_link armlab_plant
                                     armlab_control armlab_model armlab_rt
                                     nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(armlab PRIVATE ARMLAB_SOURCE_DIR="${ARMLAB_SOURCE_DIR}")
armlab_warnings(armlab)

if(ARMLAB_BUILD_GUI)
  add_subdirectory(gui)
endif()
# The h5 / mat log plugin (libarmlab_log_formats.so beside armlab, loaded only for them).
add_subdirectory(log_formats)

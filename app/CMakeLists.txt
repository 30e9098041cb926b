# `armlab`, one executable with subcommands. Each app/cmd_*.cpp registers its own subcommand
# (see command.h), so adding a subcommand touches no shared file. It links no window library:
# `armlab gui` replaces the process by `armlab-gui` (app/gui/CMakeLists.txt), the same CLI with
# only the gui subcommand, which links GLFW, OpenGL and Dear ImGui. A headless run so starts
# without loading and relocating the ten window-system libraries (exec, the dynamic loader and
# their page faults: ~4 ms of every process on this machine, bench RunProcess).
file(GLOB ARMLAB_CMD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(armlab main.cpp command.cpp stop_signal.cpp study_runner.cpp ${ARMLAB_CMD_SOURCES})
target_link_libraries(armlab PRIVATE armlab_model CLI11::CLI11 nlohmann_json::nlohmann_json
                                     Threads::Threads)
target_link_libraries(armlab PRIVATE PkgConfig::NLOPT)  # armlab tune
foreach(lib armlab_rt armlab_plant armlab_control armlab_link armlab_sim)
  if(TARGET ${lib})
    target_link_libraries(armlab PRIVATE ${lib})
  endif()
endforeach()
target_compile_definitions(armlab PRIVATE ARMLAB_SOURCE_DIR="${ARMLAB_SOURCE_DIR}")
armlab_warnings(armlab)
# Subdirectories of app/ with their own CMakeLists (the GUI's executable and loops).
foreach(sub gui)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()

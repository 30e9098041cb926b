# One executable, `armlab`, with subcommands. Each app/cmd_*.cpp registers its own subcommand
# (see command.h), so adding a subcommand touches no shared file.
file(GLOB ARMLAB_CMD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(armlab main.cpp command.cpp study_runner.cpp ${ARMLAB_CMD_SOURCES})
target_link_libraries(armlab PRIVATE armlab_model CLI11::CLI11 nlohmann_json::nlohmann_json
                                     Threads::Threads)
target_link_libraries(armlab PRIVATE PkgConfig::NLOPT)  # armlab tune
foreach(lib armlab_rt armlab_plant armlab_control armlab_link armlab_sim armlab_ui)
  if(TARGET ${lib})
    target_link_libraries(armlab PRIVATE ${lib})
  endif()
endforeach()
if(ARMLAB_BUILD_GUI AND TARGET armlab_ui)
  target_link_libraries(armlab PRIVATE PkgConfig::GLFW PkgConfig::IMGUI OpenGL::GL)
  target_compile_definitions(armlab PRIVATE ARMLAB_HAVE_GUI=1)
endif()
target_compile_definitions(armlab PRIVATE ARMLAB_SOURCE_DIR="${ARMLAB_SOURCE_DIR}")
armlab_warnings(armlab)
# Subdirectories of app/ with their own CMakeLists add sources to `armlab`.
foreach(sub gui)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()

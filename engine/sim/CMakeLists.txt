# armlab_sim: scenarios, the session (IK'd reference, controller, Bullet plant, metrics, log),
# and the small SVG plot writer. Used by the headless subcommands and by the GUI loop thread.
file(GLOB ARMLAB_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(ARMLAB_SIM_SOURCES AND TARGET armlab_plant AND TARGET armlab_control)
  add_library(armlab_sim ${ARMLAB_SIM_SOURCES})
  target_link_libraries(armlab_sim PUBLIC armlab_model armlab_control
                                   PRIVATE armlab_plant nlohmann_json::nlohmann_json
                                           PkgConfig::NLOPT)  # tune.cpp
  target_compile_definitions(armlab_sim PRIVATE ARMLAB_SOURCE_DIR="${ARMLAB_SOURCE_DIR}")
  # log_sink.cpp loads the h5 / mat plugin (app/log_formats) beside the executable, else here.
  target_compile_definitions(armlab_sim PRIVATE
    ARMLAB_LOG_FORMATS_PLUGIN="${CMAKE_BINARY_DIR}/app/libarmlab_log_formats.so")
  target_link_libraries(armlab_sim PRIVATE ${CMAKE_DL_LIBS})
  armlab_warnings(armlab_sim)
endif()

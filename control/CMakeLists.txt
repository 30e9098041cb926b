# armlab_control: IK, trajectories, RBF network, disturbance observer, controllers.
# Depends on Eigen and engine's model headers only: never on Bullet, GLFW or ImGui.
file(GLOB ARMLAB_CONTROL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(ARMLAB_CONTROL_SOURCES)
  add_library(armlab_control ${ARMLAB_CONTROL_SOURCES})
  target_link_libraries(armlab_control PUBLIC armlab_model)
  armlab_warnings(armlab_control)
endif()

# armlab_control: IK, trajectories, RBF network, disturbance observer, controllers.
# Depends on Eigen and engine's model headers only: never on Bullet, GLFW or ImGui.
set(ARMLAB_CONTROL_SOURCES controllers.cpp disturbance_observer.cpp ik.cpp param_table.cpp
                           rbf_network.cpp trajectory.cpp)
list(TRANSFORM ARMLAB_CONTROL_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
set(ARMLAB_CONTROL_SOURCES ${ARMLAB_CONTROL_SOURCES} PARENT_SCOPE)  # control_no_alloc_tests
add_library(armlab_control ${ARMLAB_CONTROL_SOURCES})
armlab_publish(armlab_control control)
target_link_libraries(armlab_control PUBLIC armlab_model)
armlab_warnings(armlab_control)

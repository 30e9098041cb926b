# Tools that measure and design (not tests): control_design, the gain-design tool for control/
# on the pure-Eigen plant of tests/control/arm_sim.h (and the Bullet plant when built).
add_executable(control_design design.cpp)
target_link_libraries(control_design PRIVATE armlab_control armlab_plant armlab_test_common)
target_compile_definitions(control_design PRIVATE ARMLAB_SOURCE_DIR="${ARMLAB_SOURCE_DIR}")
armlab_warnings(control_design)
# host_stalls: how often the host stops a CPU outright (the link window test's probe).
add_executable(host_stalls host_stalls.cpp)
target_link_libraries(host_stalls PRIVATE armlab_test_common Threads::Threads)
armlab_warnings(host_stalls)

# Control tests (label `control`). The gain-design tool lives in bench/tools/.
add_executable(control_tests
  ik_test.cpp
  trajectory_test.cpp
  ndo_test.cpp
  controllers_test.cpp
)
target_link_libraries(control_tests PRIVATE armlab_control armlab_test_common GTest::gtest_main)
armlab_warnings(control_tests)
# `slow`: the two closed-loop runs over whole trajectories (about 4 s each on an idle machine).
set(CONTROL_SLOW_TESTS
    "Controllers.PaperSpiralMeetsTable4WithDefaultGains:Controllers.TrackSmoothJointTrajectoryOnTheEigenPlant")
armlab_discover_tests(control_tests TEST_FILTER "-${CONTROL_SLOW_TESTS}" LABELS control unit DISCOVERY_TIMEOUT 60)
armlab_discover_tests(control_tests TEST_FILTER "${CONTROL_SLOW_TESTS}" LABELS control slow DISCOVERY_TIMEOUT 60)

# `armlab ik` as a user runs it.
add_test(NAME control_cmd_ik_random
  COMMAND ${CMAKE_COMMAND} -DARMLAB=$<TARGET_FILE:armlab> -DOUT=${CMAKE_CURRENT_BINARY_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmd_ik_test.cmake)
set_tests_properties(control_cmd_ik_random PROPERTIES LABELS "control;cli;slow")


# No allocation in the real-time paths: the control sources again, with Eigen's runtime
# allocation check and assertions enabled.
add_executable(control_no_alloc_tests no_alloc_test.cpp ${ARMLAB_CONTROL_SOURCES})
target_compile_definitions(control_no_alloc_tests PRIVATE EIGEN_RUNTIME_NO_MALLOC)
target_compile_options(control_no_alloc_tests PRIVATE -UNDEBUG)
target_link_libraries(control_no_alloc_tests PRIVATE armlab_model GTest::gtest_main)
target_include_directories(control_no_alloc_tests PRIVATE ${CMAKE_BINARY_DIR}/include/armlab_control)
armlab_warnings(control_no_alloc_tests)
armlab_discover_tests(control_no_alloc_tests LABELS control unit DISCOVERY_TIMEOUT 60)

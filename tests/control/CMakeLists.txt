# Control tests (label `control`) and the gain-design tool (not a test).
add_executable(control_tests
  test_ik.cpp
  test_trajectory.cpp
  test_ndo.cpp
  test_controllers.cpp
)
target_link_libraries(control_tests PRIVATE armlab_control GTest::gtest_main)
armlab_warnings(control_tests)
gtest_discover_tests(control_tests PROPERTIES LABELS control DISCOVERY_TIMEOUT 60)

# `armlab ik` as a user runs it.
add_test(NAME control_cmd_ik_random
  COMMAND ${CMAKE_COMMAND} -DARMLAB=$<TARGET_FILE:armlab> -DOUT=${CMAKE_CURRENT_BINARY_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmd_ik_test.cmake)
set_tests_properties(control_cmd_ik_random PROPERTIES LABELS control)

add_executable(control_design design.cpp)
target_link_libraries(control_design PRIVATE armlab_control)
armlab_warnings(control_design)

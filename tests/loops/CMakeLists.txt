# The GUI's loop threads without a window (labels `loops`, `tsan`): LinkLoop against the
# emulator on a pty, and LinkLoop mirroring SimLoop. Real time: RUN_SERIAL like the pty tests.
if(NOT TARGET armlab_loops)
  return()
endif()
# tsan-target: armlab_loop_tests
add_executable(armlab_loop_tests loop_test.cpp)
target_link_libraries(armlab_loop_tests PRIVATE armlab_loops armlab_link GTest::gtest_main)
target_compile_definitions(armlab_loop_tests PRIVATE
                           LOOPS_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}")
armlab_warnings(armlab_loop_tests)
armlab_discover_tests(armlab_loop_tests LABELS loops tsan slow DISCOVERY_TIMEOUT 30
                     PROPERTIES RUN_SERIAL TRUE)

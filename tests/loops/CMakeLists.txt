# The GUI's loop threads without a window (labels `loops`, `tsan`): LinkLoop against the
# emulator on a pty, LinkLoop mirroring SimLoop, and the background tuning worker. Real time: RUN_SERIAL like the pty tests.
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

# The GUI's background gain tuning (TuneWorker): no pty, no real time, so not serial.
# tsan-target: armlab_tune_worker_tests
add_executable(armlab_tune_worker_tests tune_worker_test.cpp)
target_link_libraries(armlab_tune_worker_tests PRIVATE armlab_loops armlab_sim GTest::gtest_main)
target_compile_definitions(armlab_tune_worker_tests PRIVATE
                           LOOPS_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}")
armlab_warnings(armlab_tune_worker_tests)
armlab_discover_tests(armlab_tune_worker_tests LABELS loops tsan unit DISCOVERY_TIMEOUT 30
                     PROPERTIES TIMEOUT 600)

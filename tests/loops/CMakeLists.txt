# The GUI's loop threads without a window (labels `loops`, `tsan`): LinkLoop against the
# emulator on a pty, LinkLoop mirroring SimLoop, and the background tuning worker. Real time: RUN_SERIAL like the pty tests.
# tsan-target: link_loop_tests
add_executable(link_loop_tests link_loop_test.cpp)
target_link_libraries(link_loop_tests PRIVATE armlab_loops armlab_link GTest::gtest_main)
target_compile_definitions(link_loop_tests PRIVATE
                           LOOPS_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}")
armlab_warnings(link_loop_tests)
armlab_discover_tests(link_loop_tests LABELS loops tsan slow DISCOVERY_TIMEOUT 30
                     PROPERTIES RUN_SERIAL TRUE)

# The GUI's background gain tuning (TuneWorker): no pty, no real time, so not serial.
# tsan-target: tune_worker_tests
add_executable(tune_worker_tests tune_worker_test.cpp)
target_link_libraries(tune_worker_tests PRIVATE armlab_loops armlab_lab GTest::gtest_main)
target_compile_definitions(tune_worker_tests PRIVATE
                           LOOPS_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}")
armlab_warnings(tune_worker_tests)
armlab_discover_tests(tune_worker_tests LABELS loops tsan unit DISCOVERY_TIMEOUT 30
                     PROPERTIES TIMEOUT 600)

# SimLoop, the GUI's simulation loop thread, without a window (settings, commands, recording,
# the seven-joint arm).
add_executable(sim_loop_tests sim_loop_test.cpp)
target_link_libraries(sim_loop_tests PRIVATE armlab_loops armlab_lab armlab_test_common
                                            nlohmann_json::nlohmann_json GTest::gtest_main)
armlab_warnings(sim_loop_tests)
armlab_discover_tests(sim_loop_tests LABELS loops slow PROPERTIES TIMEOUT 120)

# The scopes' min/max decimation of the fast-forward (header only, no thread).
add_executable(loops_unit_tests plot_decimator_test.cpp)
target_link_libraries(loops_unit_tests PRIVATE armlab_loops GTest::gtest_main)
armlab_warnings(loops_unit_tests)
armlab_discover_tests(loops_unit_tests LABELS loops unit DISCOVERY_TIMEOUT 30)

# The GUI's background frequency response (FreqWorker), and the bandwidth lesson on it.
# tsan-target: freq_worker_tests
add_executable(freq_worker_tests freq_worker_test.cpp)
target_link_libraries(freq_worker_tests PRIVATE armlab_loops armlab_lab GTest::gtest_main)
armlab_warnings(freq_worker_tests)
armlab_discover_tests(freq_worker_tests LABELS loops tsan unit DISCOVERY_TIMEOUT 30
                     PROPERTIES TIMEOUT 600)

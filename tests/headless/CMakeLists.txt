# Headless tests (label `headless`): the real `armlab` command line (run with the paper
# scenario's expect block, bad scenario files, divergence, sweep, compare; label `slow`) and
# the session API (no allocation per tick, live settings; `unit`, also under ThreadSanitizer).
# The session API without the armlab binary (fast, also under ThreadSanitizer).
# tsan-target: session_tests
add_executable(session_tests session_test.cpp session_dof_test.cpp ndo_session_test.cpp
                             session_inputs_test.cpp session_test_events.cpp
                                    number_format_test.cpp reference_file_test.cpp
                                    log_stream_test.cpp)
target_link_libraries(session_tests PRIVATE armlab_lab armlab_model armlab_test_common
                                             nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(session_tests PRIVATE
                             HEADLESS_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
armlab_warnings(session_tests)
armlab_discover_tests(session_tests LABELS headless tsan unit
                       DISCOVERY_TIMEOUT 60)

# The real command line (slow).
add_executable(headless_cli_tests cli_test.cpp learning_test.cpp lesson_test.cpp
                                       ndo_test.cpp robust_cli_test.cpp seven_joint_cli_test.cpp
                                  input_cli_test.cpp events_cli_test.cpp freqresp_cli_test.cpp
                                  output_contract_test.cpp log_stream_cli_test.cpp)
target_link_libraries(headless_cli_tests PRIVATE armlab_lab armlab_model armlab_test_common
                                              nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(headless_cli_tests PRIVATE ARMLAB_EXE="$<TARGET_FILE:armlab>"
                             HEADLESS_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
add_dependencies(headless_cli_tests armlab)
armlab_warnings(headless_cli_tests)
armlab_discover_tests(headless_cli_tests LABELS headless cli slow
                       DISCOVERY_TIMEOUT 60)

# The real 7-joint arm end to end (assets/r7f_right_arm.urdf, the real_arm_* scenarios, the
# link on the emulator).
add_test(NAME real_arm_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/real_arm_test.sh
                                   $<TARGET_FILE:armlab> ${CMAKE_SOURCE_DIR})
set_tests_properties(real_arm_cli PROPERTIES LABELS "headless;link;slow" TIMEOUT 600 RUN_SERIAL TRUE)

# Headless tests (label `headless`): the real `armlab` command line (run with the paper
# scenario's expect block, bad scenario files, divergence, sweep, compare; label `slow`) and
# the session API (no allocation per tick, live settings; `unit`, also under ThreadSanitizer).
if(TARGET armlab_sim)
  file(GLOB HEADLESS_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  # session_test*.cpp: the session API, without the armlab binary.
  file(GLOB SESSION_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/session_test*.cpp)
  list(REMOVE_ITEM HEADLESS_TEST_SOURCES ${SESSION_TEST_SOURCES})
  # tsan-target: armlab_session_tests
  add_executable(armlab_session_tests ${SESSION_TEST_SOURCES})
  target_link_libraries(armlab_session_tests PRIVATE armlab_sim armlab_model
                                             nlohmann_json::nlohmann_json GTest::gtest_main)
  target_compile_definitions(armlab_session_tests PRIVATE
                             HEADLESS_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  armlab_warnings(armlab_session_tests)
  armlab_discover_tests(armlab_session_tests LABELS headless tsan unit
                       DISCOVERY_TIMEOUT 60)

  add_executable(armlab_headless_tests ${HEADLESS_TEST_SOURCES})
  target_link_libraries(armlab_headless_tests PRIVATE armlab_sim armlab_model
                                              nlohmann_json::nlohmann_json GTest::gtest_main)
  target_compile_definitions(armlab_headless_tests PRIVATE ARMLAB_EXE="$<TARGET_FILE:armlab>"
                             HEADLESS_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  add_dependencies(armlab_headless_tests armlab)
  armlab_warnings(armlab_headless_tests)
  armlab_discover_tests(armlab_headless_tests LABELS headless cli slow
                       DISCOVERY_TIMEOUT 60)
endif()

# The real 7-joint arm end to end (assets/r7f_right_arm.urdf, the real_arm_* scenarios, the
# link on the emulator).
if(TARGET armlab)
  add_test(NAME real_arm_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/real_arm_test.sh
                                     $<TARGET_FILE:armlab> ${CMAKE_SOURCE_DIR})
  set_tests_properties(real_arm_cli PROPERTIES LABELS "headless;link;slow" TIMEOUT 600 RUN_SERIAL TRUE)
endif()

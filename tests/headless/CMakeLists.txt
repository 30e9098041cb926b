# Headless tests (label `headless`): the real `armlab` command line (run with the paper
# scenario's expect block, bad scenario files, divergence, sweep, compare) and the session API
# (no allocation per tick, live settings).
if(TARGET armlab_sim)
  file(GLOB HEADLESS_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  add_executable(armlab_headless_tests ${HEADLESS_TEST_SOURCES})
  target_link_libraries(armlab_headless_tests PRIVATE armlab_sim armlab_model
                                              nlohmann_json::nlohmann_json GTest::gtest_main)
  target_compile_definitions(armlab_headless_tests PRIVATE ARMLAB_EXE="$<TARGET_FILE:armlab>"
                             HEADLESS_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  add_dependencies(armlab_headless_tests armlab)
  armlab_warnings(armlab_headless_tests)
  gtest_discover_tests(armlab_headless_tests PROPERTIES LABELS headless DISCOVERY_TIMEOUT 60)
endif()

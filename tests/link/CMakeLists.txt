# Robot-link tests (label `link`): codec, fuzzing, stroke tables, emulator and LinkSession end
# to end over real pseudo-terminals.
add_executable(armlab_link_tests
  test_frame.cpp
  test_stroke.cpp
  test_session.cpp
  test_trajectory.cpp
)
target_link_libraries(armlab_link_tests PRIVATE armlab_link GTest::gtest GTest::gtest_main)
armlab_warnings(armlab_link_tests)
gtest_discover_tests(armlab_link_tests PROPERTIES LABELS link DISCOVERY_TIMEOUT 30)

# The command line, as a user runs it (needs the armlab executable).
if(TARGET armlab)
  add_test(NAME link_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:armlab>)
  set_tests_properties(link_cli PROPERTIES LABELS link TIMEOUT 120)
endif()

# Robot-link tests (label `link`): codec, fuzzing, stroke tables, emulator and LinkSession end
# to end over real pseudo-terminals.
add_executable(armlab_link_tests
  test_frame.cpp
  test_stroke.cpp
  test_session.cpp
)
target_link_libraries(armlab_link_tests PRIVATE armlab_link GTest::gtest GTest::gtest_main)
armlab_warnings(armlab_link_tests)
gtest_discover_tests(armlab_link_tests PROPERTIES LABELS link DISCOVERY_TIMEOUT 30)

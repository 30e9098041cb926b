# Robot-link tests (label `link`): codec, fuzzing, stroke tables and trajectories (unit), then
# LinkSession and the emulator end to end over real pseudo-terminals (pty).
add_executable(link_tests
  frame_test.cpp
  stroke_test.cpp
  trajectory_test.cpp
)
target_link_libraries(link_tests PRIVATE armlab_link GTest::gtest GTest::gtest_main)
armlab_warnings(link_tests)
# The ten-million-frame fuzz run is `slow` (seconds); the rest is `unit`.
armlab_discover_tests(link_tests TEST_FILTER "-FrameFuzz.*" LABELS link unit DISCOVERY_TIMEOUT 30)
armlab_discover_tests(link_tests TEST_FILTER "FrameFuzz.*" LABELS link slow DISCOVERY_TIMEOUT 30)

# The pty tests run the link in real time (50 Hz, a 18 ms reply window): RUN_SERIAL keeps CPU-
# heavy tests of other areas from starving the link and emulator threads.
# tsan-target: link_pty_tests
add_executable(link_pty_tests link_session_test.cpp)
target_link_libraries(link_pty_tests PRIVATE armlab_link armlab_test_common GTest::gtest GTest::gtest_main)
armlab_warnings(link_pty_tests)
armlab_discover_tests(link_pty_tests LABELS link tsan slow DISCOVERY_TIMEOUT 30
                     PROPERTIES RUN_SERIAL TRUE)

# The command line, as a user runs it (needs the armlab executable).
add_test(NAME link_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:armlab>)
set_tests_properties(link_cli PROPERTIES LABELS "link;cli;slow" TIMEOUT 300 RUN_SERIAL TRUE)

# The soak (label `soak`, Release only: scripts/test.sh leaves it out of the sanitizer stages):
# the link on the emulator for ARMLAB_SOAK_SECONDS (default 60), execute then monitor; memory,
# events and round trips flat. Not RUN_SERIAL (it would add its whole minute to the suite's
# wall time); its threads use SCHED_FIFO when permitted, and it tolerates one miss in 1000.
add_executable(link_soak_tests link_soak_test.cpp)
target_link_libraries(link_soak_tests PRIVATE armlab_link GTest::gtest GTest::gtest_main)
armlab_warnings(link_soak_tests)
add_test(NAME link_soak COMMAND link_soak_tests)
set_tests_properties(link_soak PROPERTIES LABELS "link;slow;soak" TIMEOUT 240)

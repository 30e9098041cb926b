# UI tests (label `ui`): the scope's data structures without a window, and the real binary in a
# real window under Xvfb driven by xdotool.
if(NOT TARGET armlab_ui)
  return()
endif()
add_executable(ui_scope_test scope_test.cpp run_history_test.cpp)
target_link_libraries(ui_scope_test PRIVATE armlab_ui GTest::gtest_main Threads::Threads
                                    nlohmann_json::nlohmann_json)
armlab_warnings(ui_scope_test)
gtest_discover_tests(ui_scope_test PROPERTIES LABELS ui)

if(TARGET armlab_sim)
  add_executable(ui_window_test gui_window_test.cpp)
  target_include_directories(ui_window_test SYSTEM PRIVATE /usr/include/stb)
  target_link_libraries(ui_window_test PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json)
  target_compile_definitions(ui_window_test PRIVATE ARMLAB_EXE="$<TARGET_FILE:armlab>")
  add_dependencies(ui_window_test armlab)
  armlab_warnings(ui_window_test)
  gtest_discover_tests(ui_window_test PROPERTIES LABELS ui TIMEOUT 180 RUN_SERIAL TRUE)
endif()

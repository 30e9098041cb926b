# UI tests (label `ui`): the scope's data structures without a window, and the real binary in a
# real window under Xvfb driven by xdotool.
# ui/ opens no device, starts no thread, links neither Bullet nor the robot link (issue 8).
add_test(NAME ui_rules
         COMMAND ${CMAKE_COMMAND} -DUI_DIR=${ARMLAB_SOURCE_DIR}/ui
                 "-DUI_LIBS=$<JOIN:$<TARGET_PROPERTY:armlab_ui,LINK_LIBRARIES>,$<COMMA>>"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/ui_rules.cmake)
set_tests_properties(ui_rules PROPERTIES LABELS "ui;unit")
add_executable(ui_scope_tests scope_test.cpp run_history_test.cpp gui_settings_test.cpp
                              controller_sections_test.cpp panels_test.cpp floor_test.cpp
                              gains_panel_test.cpp)
target_link_libraries(ui_scope_tests PRIVATE armlab_ui GTest::gtest_main Threads::Threads
                                    nlohmann_json::nlohmann_json)
target_compile_definitions(ui_scope_tests PRIVATE ARMLAB_SOURCE_DIR="${ARMLAB_SOURCE_DIR}")
armlab_warnings(ui_scope_tests)
armlab_discover_tests(ui_scope_tests LABELS ui unit)

# One file per topic; window_fixture.h is their shared fixture.
add_executable(ui_window_tests gui_window_test.cpp gui_window_disturbances_test.cpp
                               gui_window_frequency_test.cpp gui_window_gains_test.cpp gui_window_ghost_test.cpp
                               gui_window_grab_test.cpp gui_window_link_test.cpp
                               gui_window_timeline_test.cpp gui_window_firsthour_test.cpp
                               window_fixture.cpp)
target_include_directories(ui_window_tests SYSTEM PRIVATE /usr/include/stb)
target_link_libraries(ui_window_tests PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json
                                              armlab_exchange  # disturbance.h
                                              armlab_test_common)  # cpu_stall_probe.h
target_compile_definitions(ui_window_tests PRIVATE ARMLAB_EXE="$<TARGET_FILE:armlab>")
add_dependencies(ui_window_tests armlab)
armlab_warnings(ui_window_tests)
armlab_discover_tests(ui_window_tests LABELS ui slow PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE)

# UI tests (label `ui`): the scope's data structures without a window, and the real binary in a
# real window under Xvfb driven by xdotool.
if(NOT TARGET armlab_ui)
  return()
endif()
# ui/ opens no device, starts no thread, links neither Bullet nor the robot link (issue 8).
add_test(NAME ui_rules
         COMMAND ${CMAKE_COMMAND} -DUI_DIR=${ARMLAB_SOURCE_DIR}/ui
                 "-DUI_LIBS=$<JOIN:$<TARGET_PROPERTY:armlab_ui,LINK_LIBRARIES>,$<COMMA>>"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/ui_rules.cmake)
set_tests_properties(ui_rules PROPERTIES LABELS "ui;unit")
add_executable(ui_scope_test scope_test.cpp run_history_test.cpp gui_settings_test.cpp)
target_link_libraries(ui_scope_test PRIVATE armlab_ui GTest::gtest_main Threads::Threads
                                    nlohmann_json::nlohmann_json)
target_compile_definitions(ui_scope_test PRIVATE ARMLAB_SOURCE_DIR="${ARMLAB_SOURCE_DIR}")
target_include_directories(ui_scope_test PRIVATE ${ARMLAB_SOURCE_DIR})
armlab_warnings(ui_scope_test)
armlab_discover_tests(ui_scope_test LABELS ui unit)

if(TARGET armlab_sim)
  add_executable(ui_window_test gui_window_test.cpp)
  target_include_directories(ui_window_test SYSTEM PRIVATE /usr/include/stb)
  target_include_directories(ui_window_test PRIVATE ${ARMLAB_SOURCE_DIR})
  target_link_libraries(ui_window_test PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json)
  target_compile_definitions(ui_window_test PRIVATE ARMLAB_EXE="$<TARGET_FILE:armlab>")
  add_dependencies(ui_window_test armlab)
  armlab_warnings(ui_window_test)
  armlab_discover_tests(ui_window_test LABELS ui slow PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE)
endif()

# The GUI's loop thread without a window: compiled from app/gui/sim_loop.cpp.
if(TARGET armlab_sim AND TARGET armlab_link)
  add_executable(ui_sim_loop_test sim_loop_test.cpp ${ARMLAB_SOURCE_DIR}/app/gui/sim_loop.cpp)
  target_link_libraries(ui_sim_loop_test PRIVATE armlab_sim armlab_link nlohmann_json::nlohmann_json
                                         GTest::gtest_main Threads::Threads)
  armlab_warnings(ui_sim_loop_test)
  armlab_discover_tests(ui_sim_loop_test LABELS ui slow PROPERTIES TIMEOUT 120)
endif()

include(ArmlabTesting)
# Reference data outside the repo; tests that use it skip when it is absent.
add_compile_definitions(ARMLAB_SHARED_DIR="${ARMLAB_SHARED_DIR}"
                        ARMLAB_SOURCE_DIR="${ARMLAB_SOURCE_DIR}")
# tests/common: what several test folders share (the CLI runner, temporary folders, the
# seven-joint chain, the pure-Eigen arm, the robot-interface contract); bench/ uses it too.
add_library(armlab_test_common INTERFACE)
armlab_publish(armlab_test_common tests/common)
foreach(sub model plant link control headless study loops)
  add_subdirectory(${sub})
endforeach()
if(ARMLAB_BUILD_GUI)
  add_subdirectory(ui)
endif()

# The layers of ARCHITECTURE.md's rooms table, checked on every #include of the product's
# folders, and the check itself shown failing on a deliberate violation.
add_test(NAME layer_rules COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/rules/layer_rules.sh
                                  ${ARMLAB_SOURCE_DIR})
add_test(NAME layer_rules_catches_a_forbidden_include
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/rules/violation_test.sh ${ARMLAB_SOURCE_DIR})
set_tests_properties(layer_rules layer_rules_catches_a_forbidden_include PROPERTIES LABELS
                     "rules;unit")

# No function over 120 lines (issue 23) outside the shrinking list tests/rules/long_functions.txt,
# measured by universal-ctags, and the check itself shown failing on a long function.
add_test(NAME function_length COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/rules/function_length.sh
                                      ${ARMLAB_SOURCE_DIR})
add_test(NAME function_length_catches_a_long_function
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/rules/function_length_test.sh
                 ${ARMLAB_SOURCE_DIR})
set_tests_properties(function_length function_length_catches_a_long_function PROPERTIES LABELS
                     "rules;unit")

# Every test carries `unit` or `slow` (check_labels.cmake); `ctest -L unit -j2` is the fast set.
add_test(NAME ctest_labels COMMAND ${CMAKE_COMMAND} -DCTEST=${CMAKE_CTEST_COMMAND}
                                   -DDIR=${CMAKE_BINARY_DIR} -P
                                   ${CMAKE_CURRENT_SOURCE_DIR}/check_labels.cmake)
set_tests_properties(ctest_labels PROPERTIES LABELS unit)

include(ArmlabTesting)
# Reference data outside the repo; tests that use it skip when it is absent.
add_compile_definitions(ARMLAB_SHARED_DIR="${ARMLAB_SHARED_DIR}"
                        ARMLAB_SOURCE_DIR="${ARMLAB_SOURCE_DIR}")
foreach(sub model plant link control headless study loops ui python)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()

# Every test carries `unit` or `slow` (check_labels.cmake); `ctest -L unit -j2` is the fast set.
add_test(NAME ctest_labels COMMAND ${CMAKE_COMMAND} -DCTEST=${CMAKE_CTEST_COMMAND}
                                   -DDIR=${CMAKE_BINARY_DIR} -P
                                   ${CMAKE_CURRENT_SOURCE_DIR}/check_labels.cmake)
set_tests_properties(ctest_labels PROPERTIES LABELS unit)

include(GoogleTest)
# Reference data outside the repo; tests that use it skip when it is absent.
add_compile_definitions(ARMLAB_SHARED_DIR="${ARMLAB_SHARED_DIR}"
                        ARMLAB_SOURCE_DIR="${ARMLAB_SOURCE_DIR}")
foreach(sub model plant link control headless study ui)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()

# armlab_discover_tests(<target> LABELS <label>... [gtest_discover_tests options])
#
# gtest_discover_tests with a list of labels. CMake 3.25's gtest_discover_tests writes
# `PROPERTIES LABELS "a;b"` into its generated script as `LABELS a b`, so that ctest keeps only
# the first label and reads the second as a property name. Here the discovered names go to a
# list of their own (TEST_LIST) and a second include file, read by ctest right after the
# discovery's, labels every test in that list with the whole list of labels.
include_guard(GLOBAL)
include(GoogleTest)

function(armlab_discover_tests target)
  set(one TEST_FILTER TEST_PREFIX TEST_SUFFIX WORKING_DIRECTORY DISCOVERY_TIMEOUT DISCOVERY_MODE)
  cmake_parse_arguments(ARG "" "${one}" "LABELS;PROPERTIES;EXTRA_ARGS" ${ARGN})
  if(ARG_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "armlab_discover_tests(${target}): unknown ${ARG_UNPARSED_ARGUMENTS}")
  endif()
  set(forward "")
  foreach(key IN LISTS one)
    if(DEFINED ARG_${key})
      list(APPEND forward ${key} "${ARG_${key}}")
    endif()
  endforeach()
  foreach(key PROPERTIES EXTRA_ARGS)
    if(ARG_${key})
      list(APPEND forward ${key} ${ARG_${key}})
    endif()
  endforeach()
  if(NOT ARG_LABELS)
    message(FATAL_ERROR "armlab_discover_tests(${target}): LABELS is required")
  endif()
  get_property(count DIRECTORY PROPERTY ARMLAB_DISCOVERY_COUNT)
  if(NOT count)
    set(count 0)
  endif()
  math(EXPR count "${count} + 1")
  set_property(DIRECTORY PROPERTY ARMLAB_DISCOVERY_COUNT ${count})
  set(list_var "${target}_TESTS_${count}")
  gtest_discover_tests(${target} TEST_LIST ${list_var} ${forward})
  set(script "${CMAKE_CURRENT_BINARY_DIR}/${target}_labels_${count}.cmake")
  file(WRITE "${script}"
       "foreach(t IN LISTS ${list_var})\n"
       "  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${ARG_LABELS}\")\n"
       "endforeach()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${script}")
endfunction()

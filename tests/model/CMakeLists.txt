add_executable(model_tests model_test.cpp kdl_test.cpp urdf_loader_test.cpp kdl_from_urdf.cpp)
target_link_libraries(model_tests PRIVATE armlab_model PkgConfig::KDL PkgConfig::URDFDOM
                                         GTest::gtest_main)
armlab_warnings(model_tests)
armlab_discover_tests(model_tests LABELS model unit)

# The command line: exit codes and messages of `armlab info` on good and bad input.
add_test(NAME cli_info_asset COMMAND $<TARGET_FILE:armlab> info)
add_test(NAME cli_info_missing_file COMMAND $<TARGET_FILE:armlab> info --urdf /nonexistent/arm.urdf)
set_tests_properties(cli_info_missing_file PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli_info_exit_codes
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_info_test.sh $<TARGET_FILE:armlab>
                 ${ARMLAB_SHARED_DIR})
set_tests_properties(cli_info_asset cli_info_missing_file cli_info_exit_codes
                     PROPERTIES LABELS "model;cli;slow")
set_tests_properties(cli_info_exit_codes PROPERTIES SKIP_RETURN_CODE 77)

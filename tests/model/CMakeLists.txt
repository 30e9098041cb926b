add_executable(model_tests model_test.cpp kdl_test.cpp urdf_loader_test.cpp input_checks_test.cpp
                           kdl_from_urdf.cpp)
target_link_libraries(model_tests PRIVATE armlab_model PkgConfig::KDL PkgConfig::URDFDOM
                                         GTest::gtest_main)
armlab_warnings(model_tests)
armlab_discover_tests(model_tests LABELS model unit)

# The command line: exit codes and messages of `armlab info` on good and bad input.
add_test(NAME cli_info_asset COMMAND $<TARGET_FILE:armlab> info)
# The asset's chain as a user reads it: six revolute joints, M(0) and G(0) printed.
set_tests_properties(cli_info_asset PROPERTIES PASS_REGULAR_EXPRESSION
                     "chain link0 -> tool \\(6 joints\\).*M\\(0\\) \\[kg m\\^2\\]:.*G\\(0\\) \\[N m\\]:")
# A missing file: exit 2 (bad input, not a crash or a failed run), the file named.
add_test(NAME cli_info_missing_file
         COMMAND bash ${ARMLAB_SOURCE_DIR}/tests/common/expect_exit.sh 2 /nonexistent/arm.urdf
                 $<TARGET_FILE:armlab> info --urdf /nonexistent/arm.urdf)
add_test(NAME cli_info_exit_codes
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_info_test.sh $<TARGET_FILE:armlab>
                 ${ARMLAB_SHARED_DIR})
set_tests_properties(cli_info_asset cli_info_missing_file cli_info_exit_codes
                     PROPERTIES LABELS "model;cli;slow")
set_tests_properties(cli_info_exit_codes PROPERTIES SKIP_RETURN_CODE 77)

# Study tests: `armlab sweep` (grids, Monte Carlo, resume, bad input), `armlab tune` and the
# gain-set files, through the real command line (label `headless`); the Slurm backend on a
# single-node cluster started by the test itself (label `slurm`, tests/study/slurm_test.sh).
if(TARGET armlab_sim)
  add_executable(armlab_study_tests study_cli_test.cpp study_contract_test.cpp)
  target_link_libraries(armlab_study_tests PRIVATE armlab_sim nlohmann_json::nlohmann_json
                                           GTest::gtest_main)
  target_compile_definitions(armlab_study_tests PRIVATE ARMLAB_EXE="$<TARGET_FILE:armlab>"
                             CLI_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  add_dependencies(armlab_study_tests armlab)
  armlab_warnings(armlab_study_tests)
  armlab_discover_tests(armlab_study_tests LABELS headless cli slow
                       DISCOVERY_TIMEOUT 60)
  add_test(NAME slurm_job_array_matches_local
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm_test.sh $<TARGET_FILE:armlab>
                   ${ARMLAB_SOURCE_DIR})
  set_tests_properties(slurm_job_array_matches_local PROPERTIES LABELS "slurm;study;slow"
                       SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE)
endif()

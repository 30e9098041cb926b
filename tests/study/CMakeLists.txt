# Study tests: `armlab sweep` (grids, Monte Carlo, resume, bad input), `armlab tune` and the
# gain-set files, through the real command line (label `headless`); the Slurm backend on a
# single-node cluster started by the test itself (label `slurm`, tests/study/slurm_test.sh).
  add_executable(study_tests study_cli_test.cpp study_contract_test.cpp study_workers_test.cpp)
  target_link_libraries(study_tests PRIVATE armlab_lab armlab_test_common nlohmann_json::nlohmann_json
                                           GTest::gtest_main)
  target_compile_definitions(study_tests PRIVATE ARMLAB_EXE="$<TARGET_FILE:armlab>"
                             CLI_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  add_dependencies(study_tests armlab)
  armlab_warnings(study_tests)
  armlab_discover_tests(study_tests LABELS headless cli slow
                       DISCOVERY_TIMEOUT 60)
  add_test(NAME slurm_job_array_matches_local
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm_test.sh $<TARGET_FILE:armlab>
                   ${ARMLAB_SOURCE_DIR})
  set_tests_properties(slurm_job_array_matches_local PROPERTIES LABELS "slurm;study;slow"
                       SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE)

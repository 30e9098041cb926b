# Plant tests (label `plant`): Bullet against the analytic model, friction/disturbance
# bookkeeping, limits, divergence, and the `armlab sim` command line.
add_executable(plant_tests plant_test.cpp plant_robot_test.cpp plant_rt_test.cpp
                                  sim_cli_test.cpp)
target_link_libraries(plant_tests PRIVATE armlab_plant armlab_model armlab_test_common
                                                 GTest::gtest_main)
target_compile_definitions(plant_tests PRIVATE ARMLAB_EXE="$<TARGET_FILE:armlab>")
add_dependencies(plant_tests armlab)
armlab_warnings(plant_tests)
# `slow`: the `armlab sim` command line and the two long accuracy runs (seconds each); the
# rest is `unit`.
set(PLANT_SLOW_TESTS
    "SimCommand.*:PlantAccuracy.FreeMotionAgainstAnalyticRk4:PlantAccuracy.TrackedMotionWithPaperFriction")
armlab_discover_tests(plant_tests TEST_FILTER "-${PLANT_SLOW_TESTS}" LABELS plant unit DISCOVERY_TIMEOUT 60)
armlab_discover_tests(plant_tests TEST_FILTER "${PLANT_SLOW_TESTS}" LABELS plant slow DISCOVERY_TIMEOUT 60)

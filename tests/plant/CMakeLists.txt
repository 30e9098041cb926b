# Plant tests (label `plant`): Bullet against the analytic model, friction/disturbance
# bookkeeping, limits, divergence, and the `armlab sim` command line.
file(GLOB PLANT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(armlab_plant_tests ${PLANT_TEST_SOURCES})
target_link_libraries(armlab_plant_tests PRIVATE armlab_plant armlab_model GTest::gtest_main)
target_compile_definitions(armlab_plant_tests PRIVATE ARMLAB_EXE="$<TARGET_FILE:armlab>")
add_dependencies(armlab_plant_tests armlab)
armlab_warnings(armlab_plant_tests)
# `slow`: the `armlab sim` command line and the two long accuracy runs (seconds each); the
# rest is `unit`.
set(PLANT_SLOW_TESTS
    "SimCommand.*:PlantAccuracy.FreeMotionAgainstAnalyticRk4:PlantAccuracy.TrackedMotionWithPaperFriction")
armlab_discover_tests(armlab_plant_tests TEST_FILTER "-${PLANT_SLOW_TESTS}" LABELS plant unit DISCOVERY_TIMEOUT 60)
armlab_discover_tests(armlab_plant_tests TEST_FILTER "${PLANT_SLOW_TESTS}" LABELS plant slow DISCOVERY_TIMEOUT 60)

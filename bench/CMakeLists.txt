add_executable(armlab_bench bench_main.cpp bench_model.cpp bench_control.cpp bench_plant.cpp
                            bench_scaling.cpp bench_headless.cpp bench_freqresp.cpp bench_study.cpp
                            bench_state.cpp)
target_link_libraries(armlab_bench PRIVATE armlab_lab armlab_plant armlab_control armlab_model
                                           PkgConfig::KDL benchmark::benchmark
                                           nlohmann_json::nlohmann_json)
target_compile_definitions(armlab_bench PRIVATE ARMLAB_SOURCE_DIR="${ARMLAB_SOURCE_DIR}")
# RunProcess: the whole `armlab run` process against its own stepping.
target_compile_definitions(armlab_bench PRIVATE ARMLAB_EXE="$<TARGET_FILE:armlab>")
add_dependencies(armlab_bench armlab)
armlab_warnings(armlab_bench)
add_subdirectory(tools)

# libFuzzer targets (clang, -fsanitize=fuzzer,address,undefined), a project of its own so that
# scripts/fuzz.sh builds only these into build/fuzz:
#   cmake -S tests/fuzz -B build/fuzz -DCMAKE_CXX_COMPILER=clang++
# Each target compiles the sources it exercises directly (no Bullet, no GUI).
cmake_minimum_required(VERSION 3.22)
project(armlab_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
get_filename_component(ARMLAB_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)

find_package(Eigen3 REQUIRED NO_MODULE)
find_package(nlohmann_json REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)
pkg_check_modules(TINYXML REQUIRED IMPORTED_TARGET tinyxml)

set(FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
               -fno-omit-frame-pointer)
add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                    -fno-omit-frame-pointer)
add_link_options(-fsanitize=address,undefined)

set(S ${ARMLAB_SOURCE_DIR})
# The sources of armlab_model (engine/model/CMakeLists.txt), here with the fuzzer's flags.
add_library(fuzz_model STATIC ${S}/engine/model/model.cpp ${S}/engine/model/urdf_loader.cpp
                              ${S}/engine/model/dynamics.cpp ${S}/engine/model/pose_csv.cpp
                              ${S}/engine/model/r7_mapping.cpp ${S}/engine/model/r7_fit.cpp
                              ${S}/engine/model/input_file.cpp ${S}/engine/model/urdf_checks.cpp)
target_include_directories(fuzz_model PUBLIC ${S})
target_link_libraries(fuzz_model PUBLIC Eigen3::Eigen PkgConfig::URDFDOM PkgConfig::TINYXML)

function(armlab_fuzzer name)
  add_executable(${name} ${ARGN})
  target_compile_definitions(${name} PRIVATE ARMLAB_SOURCE_DIR="${S}")
  target_link_libraries(${name} PRIVATE fuzz_model)
  target_link_options(${name} PRIVATE ${FUZZ_FLAGS})
endfunction()

armlab_fuzzer(fuzz_scenario fuzz_scenario.cpp ${S}/app/lab/scenario.cpp ${S}/app/lab/metrics.cpp
              ${S}/app/lab/events.cpp
              ${S}/app/lab/work_bound.cpp ${S}/app/lab/record.cpp)
target_link_libraries(fuzz_scenario PRIVATE nlohmann_json::nlohmann_json)
armlab_fuzzer(fuzz_urdf fuzz_urdf.cpp)
armlab_fuzzer(fuzz_reference fuzz_reference.cpp ${S}/app/lab/reference_file.cpp)
target_link_libraries(fuzz_reference PRIVATE nlohmann_json::nlohmann_json)
# State files (`armlab run --from-state`): the parser, with the reference key it compares.
armlab_fuzzer(fuzz_state fuzz_state.cpp ${S}/app/lab/session_state_file.cpp
              ${S}/app/lab/reference_file.cpp)
target_link_libraries(fuzz_state PRIVATE nlohmann_json::nlohmann_json)
armlab_fuzzer(fuzz_pose_csv fuzz_pose_csv.cpp)
armlab_fuzzer(fuzz_frame fuzz_frame.cpp ${S}/engine/link/frame.cpp)
armlab_fuzzer(fuzz_faults fuzz_faults.cpp ${S}/engine/link/emulator.cpp
              ${S}/engine/link/stroke.cpp ${S}/engine/link/frame.cpp)
# The window's settings file (gui.json): the parser alone, no ImGui.
armlab_fuzzer(fuzz_gui_settings fuzz_gui_settings.cpp ${S}/ui/gui_settings.cpp)
target_link_libraries(fuzz_gui_settings PRIVATE nlohmann_json::nlohmann_json)
find_package(Threads REQUIRED)
target_link_libraries(fuzz_faults PRIVATE Threads::Threads)

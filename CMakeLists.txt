cmake_minimum_required(VERSION 3.22)
project(armlab VERSION 0.1 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ARMLAB_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ARMLAB_BUILD_GUI "Build the GUI (needs GLFW, OpenGL, Dear ImGui)" ON)
option(ARMLAB_BUILD_BENCH "Build the benchmarks" ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(ArmlabWarnings)
include(ArmlabDeps)

if(ARMLAB_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

set(ARMLAB_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
set(ARMLAB_SHARED_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../shared/reference)

enable_testing()
add_subdirectory(engine)
add_subdirectory(control)
add_subdirectory(engine/sim)  # needs armlab_control
if(ARMLAB_BUILD_GUI)
  add_subdirectory(ui)
endif()
add_subdirectory(app)
add_subdirectory(tests)
if(ARMLAB_BUILD_BENCH)
  add_subdirectory(bench)
endif()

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
option(ARMLAB_TSAN "Build with ThreadSanitizer" OFF)
option(ARMLAB_BUILD_GUI "Build the GUI (needs GLFW, OpenGL, Dear ImGui)" ON)
option(ARMLAB_BUILD_BENCH "Build the benchmarks" ON)
# The Python module `armlab` (python/, pybind11) on the same libraries as the command line. Its
# static libraries are then position-independent (-fPIC, linkable into the module's shared
# object) with -fno-semantic-interposition, so that GCC inlines and optimises across a file's
# functions as it does for -fPIE (the tick's instruction count does not change). Off in the
# sanitizer builds: their module would not load into an uninstrumented interpreter.
option(ARMLAB_BUILD_PYTHON "Build the Python module armlab (pybind11)" ON)
if(ARMLAB_SANITIZE OR ARMLAB_TSAN)
  set(ARMLAB_BUILD_PYTHON OFF)
endif()
if(ARMLAB_BUILD_PYTHON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  add_compile_options(-fno-semantic-interposition)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(ArmlabWarnings)
include(ArmlabDeps)
include(ArmlabLayers)

if(ARMLAB_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
if(ARMLAB_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

set(ARMLAB_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
set(ARMLAB_SHARED_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../shared/reference)

enable_testing()
# The layers, bottom up (ARCHITECTURE.md): engine -> control -> app/lab -> app/loops, app;
# ui/ beside the lab, sharing only ui/exchange with the loops (and the disturbance fields,
# ui/exchange/disturbance.h, with the lab's session).
add_subdirectory(engine)
add_subdirectory(control)
add_subdirectory(ui/exchange)
if(ARMLAB_BUILD_GUI)
  add_subdirectory(ui)
endif()
add_subdirectory(app)
if(ARMLAB_BUILD_PYTHON)
  add_subdirectory(python)
endif()
add_subdirectory(tests)
if(ARMLAB_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# The Python module `armlab` (pybind11, Debian's pybind11-dev): build/<kind>/python/armlab.*.so,
# on the same libraries as the `armlab` command line. Use it with Debian's interpreter, where
# python3-numpy (and h5py, scipy, matplotlib, jupyter) live:
#   PYTHONPATH=build/release/python /usr/bin/python3 -c "import armlab"
# ARMLAB_PYTHON picks the interpreter (default /usr/bin/python3, not whatever `python3` is on
# PATH: a pyenv build there has neither numpy nor the ABI Debian's packages were built for).
set(ARMLAB_PYTHON /usr/bin/python3 CACHE FILEPATH
    "The Python the module is built for and tested with (Debian's python3 with python3-numpy)")
set(Python_EXECUTABLE ${ARMLAB_PYTHON})
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)
execute_process(COMMAND ${Python_EXECUTABLE} -c "import numpy" RESULT_VARIABLE numpy_missing
                OUTPUT_QUIET ERROR_QUIET)
if(numpy_missing)
  message(WARNING "${Python_EXECUTABLE} has no numpy (scripts/deps.sh installs python3-numpy): "
                  "`import armlab` will fail")
endif()
# NO_EXTRAS: no LTO of the module's few files (the libraries it links are not LTO objects), no
# strip.
pybind11_add_module(armlab_python MODULE NO_EXTRAS module.cpp session.cpp sweep.cpp)
set_target_properties(armlab_python PROPERTIES OUTPUT_NAME armlab
                                               LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
armlab_publish(armlab_python python)
target_link_libraries(armlab_python PRIVATE armlab_lab armlab_model nlohmann_json::nlohmann_json)
# armlab.sweep runs `armlab sweep` (ARMLAB_EXE in the environment overrides this path).
target_compile_definitions(armlab_python PRIVATE ARMLAB_EXE="$<TARGET_FILE:armlab>")
add_dependencies(armlab_python armlab)
armlab_warnings(armlab_python)

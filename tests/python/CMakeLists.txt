# Python tests (label `python`): the module `armlab` (python/) with Debian's interpreter
# (ARMLAB_PYTHON), the notebook docs/notebooks/tuning.ipynb through `jupyter nbconvert
# --execute`, and `armlab run --log-format h5|mat` read by h5py and scipy.io.loadmat. One
# ctest per test method: the test_*.py files listed here are read for `def test_NAME` (the
# ctest is python_NAME) and their `# ctest-labels: ...` line.
set(env "PYTHONPATH=${CMAKE_BINARY_DIR}/python:${CMAKE_CURRENT_SOURCE_DIR}"
        "ARMLAB_EXE=$<TARGET_FILE:armlab>" "ARMLAB_SOURCE_DIR=${ARMLAB_SOURCE_DIR}"
        "ARMLAB_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp" "OMP_NUM_THREADS=1")
set(files test_log_formats.py test_python_bench.py test_python_interrupt.py
          test_python_run.py test_python_scenario.py test_python_session.py
          test_python_sweep.py test_python_threads.py)
list(TRANSFORM files PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
foreach(file IN LISTS files)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${file})
  get_filename_component(module ${file} NAME_WE)
  file(STRINGS ${file} lines REGEX "^# ctest-labels:|^class [A-Za-z0-9_]+\\(|^    def test_")
  set(labels "")
  set(class "")
  foreach(line IN LISTS lines)
    if(line MATCHES "^# ctest-labels:(.*)$")
      string(STRIP "${CMAKE_MATCH_1}" labels)
      string(REPLACE " " ";" labels "${labels}")
    elseif(line MATCHES "^class ([A-Za-z0-9_]+)\\(")
      set(class ${CMAKE_MATCH_1})
    elseif(line MATCHES "^    def test_([A-Za-z0-9_]+)")
      set(name python_${CMAKE_MATCH_1})
      add_test(NAME ${name} COMMAND ${ARMLAB_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/run_test.py
                                    ${module}.${class}.test_${CMAKE_MATCH_1})
      set_tests_properties(${name} PROPERTIES LABELS "python;${labels}" ENVIRONMENT "${env}"
                                              TIMEOUT 120 SKIP_RETURN_CODE 77)
    endif()
  endforeach()
  if(NOT labels)
    message(FATAL_ERROR "${file}: no `# ctest-labels: unit|slow ...` line")
  endif()
endforeach()
# The notebook, executed as a user's Jupyter would run it (`jupyter nbconvert` of Debian's
# python3, its kernel python3-ipykernel's, /usr/bin/python3); any cell error fails the test.
add_test(NAME python_notebook_tuning_executes
         COMMAND ${CMAKE_COMMAND} -E env ${env}
                 ${ARMLAB_PYTHON} -m jupyter nbconvert --execute --to notebook
                 --ExecutePreprocessor.kernel_name=python3 --output-dir
                 ${CMAKE_CURRENT_BINARY_DIR}/tmp --output tuning_executed
                 --ExecutePreprocessor.timeout=120
                 ${ARMLAB_SOURCE_DIR}/docs/notebooks/tuning.ipynb)
set_tests_properties(python_notebook_tuning_executes PROPERTIES LABELS "python;slow"
                     TIMEOUT 180)

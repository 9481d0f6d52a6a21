# The Python module's tests (python/README.md "Tests"): python3 scripts run by CTest with the
# module on PYTHONPATH. Skipped (with a message) where the module is not built.
if(NOT TARGET bracelet_python)
  add_test(NAME python.module COMMAND ${CMAKE_COMMAND} -E echo
           "skipped: the Python module is not built (pybind11-dev, python3-dev; python/CMakeLists.txt)")
  set_tests_properties(python.module PROPERTIES SKIP_REGULAR_EXPRESSION "skipped:")
  return()
endif()

set(_env "PYTHONPATH=${CMAKE_BINARY_DIR}/python" "PYTHONDONTWRITEBYTECODE=1")
if(BRACELET_SANITIZE)
  # The module carries the sanitizers' runtime; the interpreter does not: preload it, with
  # libstdc++ (loaded only with the module otherwise, too late for ASan to intercept its
  # __cxa_throw: the first exception then aborts). Python's own allocations at exit are not the
  # project's leaks.
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
                  OUTPUT_VARIABLE _asan OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.so
                  OUTPUT_VARIABLE _stdcxx OUTPUT_STRIP_TRAILING_WHITESPACE)
  list(APPEND _env "LD_PRELOAD=${_asan}:${_stdcxx}"
       "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1"
       "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
endif()
set(_py ${BRACELET_PYTHON_INTERPRETER})
set(_here ${CMAKE_CURRENT_SOURCE_DIR})
set(_work ${CMAKE_CURRENT_BINARY_DIR})

add_test(NAME python.orient_broad
         COMMAND ${_py} ${_here}/test_orient_broad.py $<TARGET_FILE:host-sim>
                 ${BRACELET_SHARED_DATA}/broad ${_work}/orient)
add_test(NAME python.arm_sim
         COMMAND ${_py} ${_here}/test_arm_sim.py $<TARGET_FILE:host-sim> ${_work}/arm)
add_test(NAME python.uwb COMMAND ${_py} ${_here}/test_uwb.py)
add_test(NAME python.errors COMMAND ${_py} ${_here}/test_errors.py ${_work}/arm/rec)
add_test(NAME python.readme
         COMMAND ${_py} ${_here}/test_readme.py ${CMAKE_SOURCE_DIR}/python/README.md
                 ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR} ${_py})
set_tests_properties(python.orient_broad python.arm_sim python.uwb python.errors python.readme
                     PROPERTIES ENVIRONMENT "${_env}" SKIP_RETURN_CODE 77 TIMEOUT 300)
# python.errors reads the recording python.arm_sim simulates.
set_tests_properties(python.arm_sim PROPERTIES FIXTURES_SETUP python_arm_recording)
set_tests_properties(python.errors PROPERTIES FIXTURES_REQUIRED python_arm_recording)

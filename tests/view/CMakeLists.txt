# host-sim view: the page's data side (GoogleTest) and the page in headless Chromium (skipped
# with a message where /usr/bin/chromium is absent; toolchain/setup.sh --browser installs it).
bracelet_add_test(test_view SOURCES test_view.cpp LIBS bracelet_hostsim)

find_program(BRACELET_VIEW_PYTHON3 NAMES python3 HINTS /usr/bin)
set(BRACELET_CHROMIUM /usr/bin/chromium CACHE FILEPATH "Chromium for the viewer's browser test")
if(BRACELET_VIEW_PYTHON3)
  foreach(_mode arm tag)
    add_test(NAME view.browser_${_mode}
             COMMAND ${BRACELET_VIEW_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_view_browser.py
                     $<TARGET_FILE:host-sim> ${BRACELET_CHROMIUM}
                     ${CMAKE_CURRENT_BINARY_DIR}/browser_${_mode} ${_mode})
    set_tests_properties(view.browser_${_mode} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300
                         ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
  endforeach()
else()
  message(STATUS "tests/view: no python3: the browser test is not run")
endif()

# The command line's refusals name the option or the file.
add_test(NAME view.cli_bad_rate COMMAND host-sim view out --out v.html --rate 0)
set_tests_properties(view.cli_bad_rate PROPERTIES
                     PASS_REGULAR_EXPRESSION "view: --rate '0': not a number in \\(0, 1000\\] Hz")
add_test(NAME view.cli_missing_estimate
         COMMAND host-sim view ${CMAKE_CURRENT_BINARY_DIR}/nothere --out v.html)
set_tests_properties(view.cli_missing_estimate PROPERTIES
                     PASS_REGULAR_EXPRESSION "view: .*/nothere/estimate.csv: cannot open")

# `cmake --install` into a temporary root and find_package(bracelet) from a separate project
# (packaging/check_install.sh; packaging/README.md).
set(_python "")
if(TARGET bracelet_python AND NOT BRACELET_SANITIZE)
  # (A sanitizer build's module needs the sanitizer runtime preloaded; tests/python does that.)
  set(_python ${BRACELET_PYTHON_INTERPRETER})
endif()
add_test(NAME install.find_package
         COMMAND bash ${CMAKE_SOURCE_DIR}/packaging/check_install.sh ${CMAKE_BINARY_DIR} ${_python})
set_tests_properties(install.find_package PROPERTIES TIMEOUT 300)

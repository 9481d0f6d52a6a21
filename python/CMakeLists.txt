# The Python module `bracelet` (python/README.md): pybind11 bindings of adapter.hpp, which drives the
# kernels and host-sim's whole-recording glue. Built when pybind11 (Debian: pybind11-dev) and the
# Python 3 headers (python3-dev) are found; it lands in BUILD/python/, so that
# `PYTHONPATH=build/python python3 -c "import bracelet"` works.
if(NOT TARGET bracelet_hostsim)
  return()
endif()
# Debian's python3 first: a pyenv or venv python3 earlier on PATH has no Debian numpy.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "python: pybind11 or the Python 3 headers not found (pybind11-dev, python3-dev): "
                 "the bracelet module is not built")
  return()
endif()

# The interpreter the module is built for: what tests/python and tests/install run.
set(BRACELET_PYTHON_INTERPRETER ${Python3_EXECUTABLE} CACHE INTERNAL "python3 of the module")

# NO_EXTRAS: no link-time optimisation (a minute of linking for nothing measurable here).
pybind11_add_module(bracelet_python MODULE NO_EXTRAS module.cpp adapter.cpp)
set_target_properties(bracelet_python PROPERTIES OUTPUT_NAME bracelet CXX_VISIBILITY_PRESET hidden
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_include_directories(bracelet_python PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(bracelet_python PRIVATE bracelet_hostsim bracelet_app bracelet_warnings)
target_compile_definitions(bracelet_python PRIVATE BRACELET_VERSION="${PROJECT_VERSION}")
# The static libraries the module links (and the ones they link) go into a shared object:
# position-independent code for each.
function(bracelet_pic_closure target)
  get_target_property(_type ${target} TYPE)
  if(_type STREQUAL "STATIC_LIBRARY")
    get_target_property(_pic ${target} POSITION_INDEPENDENT_CODE)
    if(_pic)
      return()  # seen
    endif()
    set_property(TARGET ${target} PROPERTY POSITION_INDEPENDENT_CODE ON)
    get_target_property(_deps ${target} LINK_LIBRARIES)
  else()
    get_target_property(_deps ${target} INTERFACE_LINK_LIBRARIES)
  endif()
  foreach(_d IN LISTS _deps)
    if(TARGET ${_d})
      get_target_property(_imported ${_d} IMPORTED)
      get_target_property(_aliased ${_d} ALIASED_TARGET)
      if(_aliased)
        set(_d ${_aliased})
      endif()
      if(NOT _imported)
        bracelet_pic_closure(${_d})
      endif()
    endif()
  endforeach()
endfunction()
bracelet_pic_closure(bracelet_hostsim)

set(BRACELET_PYTHON_INSTALL_DIR "lib/python3/dist-packages" CACHE STRING
    "Where `cmake --install` puts the bracelet module, relative to the prefix (Debian's layout)")
install(TARGETS bracelet_python LIBRARY DESTINATION ${BRACELET_PYTHON_INSTALL_DIR}
        COMPONENT host)

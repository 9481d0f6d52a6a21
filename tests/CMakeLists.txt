# GoogleTest suites mirroring the source folders, plus benchmarks. Tests that read ../shared/data find
# it through BRACELET_SHARED_DATA (default: ../shared/data beside the source tree).
set(BRACELET_SHARED_DATA "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "Real recorded data sets")

if(BRACELET_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)

  # bracelet_add_test(NAME SOURCES... [LIBS ...]): one test executable, its tests registered in CTest.
  function(bracelet_add_test name)
    cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
    add_executable(${name} ${T_SOURCES})
    target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main bracelet_warnings)
    target_compile_definitions(${name} PRIVATE
      BRACELET_SHARED_DATA="${BRACELET_SHARED_DATA}"
      BRACELET_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endfunction()

  # Every subfolder with a CMakeLists.txt is a suite (kernels, hal, mpu9250, dw1000, ...).
  file(GLOB _suites RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
  list(SORT _suites)
  foreach(f ${_suites})
    get_filename_component(sub ${f} DIRECTORY)
    if(NOT sub STREQUAL "bench")
      add_subdirectory(${sub})
    endif()
  endforeach()
endif()

if(BRACELET_BUILD_BENCH)
  add_subdirectory(bench)
endif()

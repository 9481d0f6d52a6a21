find_package(benchmark REQUIRED)
add_executable(bench-kernels bench_kernels.cpp bench_orient_best.cpp bench_arm_fusion.cpp)
target_link_libraries(bench-kernels PRIVATE bracelet_kernels bracelet_app benchmark::benchmark bracelet_warnings)

# The full node loop on the bundled traces (host-sim's replay; per simulated second).
if(TARGET bracelet_hostsim)
  add_executable(bench-node bench_node.cpp)
  target_link_libraries(bench-node PRIVATE bracelet_hostsim bracelet_app benchmark::benchmark
                        bracelet_warnings)
  target_compile_definitions(bench-node PRIVATE BRACELET_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endif()

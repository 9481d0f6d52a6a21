find_package(benchmark REQUIRED)
add_executable(bench-kernels bench_kernels.cpp bench_orient_best.cpp bench_arm_fusion.cpp)
target_link_libraries(bench-kernels PRIVATE bracelet_kernels benchmark::benchmark bracelet_warnings)

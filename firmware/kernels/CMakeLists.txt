# Header-only kernels: pure functions and small state structs over Eigen fixed-size types, templated on
# the scalar. No heap, no exceptions, no I/O.
add_library(bracelet_kernels INTERFACE)
add_library(bracelet::kernels ALIAS bracelet_kernels)
target_include_directories(bracelet_kernels INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                     $<INSTALL_INTERFACE:include>)
target_link_libraries(bracelet_kernels INTERFACE Eigen3::Eigen)

# Every kernel instantiated for double, float and fixed point, with Eigen forbidden to allocate
# (EIGEN_NO_MALLOC) and without exceptions: the proof that the kernels build for each target.
add_library(bracelet_kernels_check STATIC kernels_check.cpp kernels_check_uwb.cpp kernels_check_orient.cpp kernels_check_fusion.cpp kernels_check_calibration.cpp)
target_link_libraries(bracelet_kernels_check PRIVATE bracelet_kernels bracelet_warnings)
target_compile_definitions(bracelet_kernels_check PRIVATE EIGEN_NO_MALLOC EIGEN_NO_IO)
target_compile_options(bracelet_kernels_check PRIVATE -fno-exceptions)

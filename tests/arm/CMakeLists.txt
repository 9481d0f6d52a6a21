bracelet_add_test(test_arm
  SOURCES test_arm_model.cpp test_imu_uwb.cpp test_imu_uwb_fixes.cpp test_imu_uwb_reference.cpp
  LIBS bracelet_kernels)

# No heap, no exceptions: the arm kernels instantiated for every scalar under EIGEN_NO_MALLOC.
add_library(bracelet_arm_kernels_check STATIC arm_kernels_check.cpp)
target_link_libraries(bracelet_arm_kernels_check PRIVATE bracelet_kernels bracelet_warnings)
target_compile_definitions(bracelet_arm_kernels_check PRIVATE EIGEN_NO_MALLOC EIGEN_NO_IO)
target_compile_options(bracelet_arm_kernels_check PRIVATE -fno-exceptions)
add_dependencies(test_arm bracelet_arm_kernels_check)

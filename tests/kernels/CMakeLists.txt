bracelet_add_test(test_kernels
  SOURCES test_fixed.cpp test_quaternion.cpp test_madgwick.cpp
  LIBS bracelet_kernels)

bracelet_add_test(test_arm_fusion
  SOURCES test_arm_fusion_models.cpp test_arm_fusion_filter.cpp
  LIBS bracelet_kernels)

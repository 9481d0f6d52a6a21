bracelet_add_test(test_arm_fusion
  SOURCES test_arm_fusion_models.cpp test_arm_fusion_filter.cpp
  LIBS bracelet_kernels)
if(BRACELET_BUILD_HOST_SIM)
  bracelet_add_test(test_arm_fusion_eval SOURCES test_arm_fusion_eval.cpp test_best_settings.cpp test_arm_fusion_recovery.cpp LIBS bracelet_hostsim)
endif()

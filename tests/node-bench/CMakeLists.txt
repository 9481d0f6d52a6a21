bracelet_add_test(test_node_bench
  SOURCES test_arm_bench.cpp
  LIBS bracelet_hostsim bracelet_mpu9250 bracelet_dw1000)

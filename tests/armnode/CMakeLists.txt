bracelet_add_test(test_armnode
  SOURCES test_node_record.cpp test_arm_node.cpp test_run_bundle.cpp
  LIBS bracelet_hostsim bracelet_app)

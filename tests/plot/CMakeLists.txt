if(BRACELET_BUILD_HOST_SIM)
  bracelet_add_test(test_plot SOURCES test_svg_plot.cpp LIBS bracelet_hostsim)
endif()

target_sources(bracelet_hostsim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} /
               motion.cpp ${CMAKE_CURRENT_SOURCE_DIR} / recording.cpp ${CMAKE_CURRENT_SOURCE_DIR} /
               simulator.cpp ${CMAKE_CURRENT_SOURCE_DIR} /
               calibration.cpp ${CMAKE_CURRENT_SOURCE_DIR} /
               eval_arm.cpp ${CMAKE_CURRENT_SOURCE_DIR} / cmd_sim.cpp)

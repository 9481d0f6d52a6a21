# Device models (register-level) and their benches. One line per model.
target_sources(bracelet_hostsim PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/mpu9250_model.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/mpu9250_bench.cpp)
target_link_libraries(bracelet_hostsim PUBLIC bracelet_mpu9250)

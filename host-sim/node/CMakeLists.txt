# The two-unit node's simulated world (ArmBench): two virtual MPU-9250s and two virtual radios
# behind one hal::Spi / hal::Gpio / hal::Clock, fed from a sensor-level recording.
target_sources(bracelet_hostsim PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/arm_bench.cpp)

# The node's app loop (firmware/app): the only scheduler. Built for every target (no heap after init,
# no exceptions, no host headers); the HAL backends and main() differ per target.
add_library(bracelet_app STATIC src/imu_unit.cpp src/imu_node.cpp src/node_record.cpp src/arm_method.cpp
            src/arm_node.cpp src/polled_data_ready.cpp)
add_library(bracelet::app ALIAS bracelet_app)
target_include_directories(bracelet_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(bracelet_app PUBLIC bracelet_mpu9250 bracelet_dw1000 bracelet_kernels bracelet_hal
                      PRIVATE bracelet_warnings)
target_compile_definitions(bracelet_app PRIVATE EIGEN_NO_MALLOC EIGEN_NO_IO)

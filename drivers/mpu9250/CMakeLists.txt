# MPU-9250 + AK8963 driver over SPI or I2C, written only against hal/ interfaces: no heap, no
# exceptions, no I/O.
add_library(bracelet_mpu9250 STATIC src/mpu9250.cpp)
add_library(bracelet::mpu9250 ALIAS bracelet_mpu9250)
target_include_directories(bracelet_mpu9250 PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(bracelet_mpu9250 PUBLIC bracelet_hal PRIVATE bracelet_warnings)

# Device models (register-level) and their benches. One line per model.
target_sources(bracelet_hostsim PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/mpu9250_model.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/mpu9250_bench.cpp)
target_link_libraries(bracelet_hostsim PUBLIC bracelet_mpu9250)
# The virtual USB bridges need hal/usb's transport interface (built where libusb-1.0 is).
if(TARGET bracelet_hal_usb)
  target_sources(bracelet_hostsim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/usb_bridge_models.cpp)
  target_link_libraries(bracelet_hostsim PUBLIC bracelet_hal_usb)
endif()

# DW1000 UWB transceiver driver, the DS-TWR tag and anchor roles and the IEEE 802.15.4 frame codec.
# Written only against hal/ interfaces: no heap, no exceptions, no I/O.
add_library(bracelet_dw1000 STATIC
  dw1000.cpp
  frame.cpp
  twr.cpp)
add_library(bracelet::dw1000 ALIAS bracelet_dw1000)
target_include_directories(bracelet_dw1000 PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(bracelet_dw1000 PUBLIC bracelet_hal PRIVATE bracelet_warnings)

# host-sim view: the 3D viewer page. viewer.js and viewer.css are compiled in (view_assets.cpp,
# generated at build time from them).
set(_assets ${CMAKE_CURRENT_BINARY_DIR}/view_assets.cpp)
add_custom_command(
  OUTPUT ${_assets}
  COMMAND ${CMAKE_COMMAND} -DJS=${CMAKE_CURRENT_SOURCE_DIR}/viewer.js
          -DCSS=${CMAKE_CURRENT_SOURCE_DIR}/viewer.css -DOUT=${_assets}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/viewer.js ${CMAKE_CURRENT_SOURCE_DIR}/viewer.css
          ${CMAKE_CURRENT_SOURCE_DIR}/embed_assets.cmake
  COMMENT "Embedding the viewer's script and style")
# The library is defined one folder up: a target here runs the command before it compiles.
add_custom_target(bracelet_view_assets DEPENDS ${_assets})
add_dependencies(bracelet_hostsim bracelet_view_assets)
target_sources(bracelet_hostsim PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR}/view_data.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/view_page.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/cmd_view.cpp
  ${_assets})

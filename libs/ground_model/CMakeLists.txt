# mppi_ground_model  header-only ground-robot motion models (diff drive, omni, Ackermann, wheel speeds):
#                    the arithmetic the ground dynamics plugins' CPU loops and CUDA kernels share
add_library(mppi_ground_model INTERFACE)
add_library(mppi::ground_model ALIAS mppi_ground_model)
target_include_directories(mppi_ground_model INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(mppi_ground_model PROPERTIES EXPORT_NAME ground_model)
install(TARGETS mppi_ground_model EXPORT mppiTargets INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/mppi DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

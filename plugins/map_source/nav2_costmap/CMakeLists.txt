# `nav2_costmap` map source: Nav2's local costmap over DDS into the controller's grid.
# costmap_inbox.cpp (no DDS) is linked into the tests and the fuzz target too.
if(NOT MPPI_WITH_DDS)
  return()
endif()
add_library(mppi_costmap_inbox STATIC costmap_inbox.cpp)
target_include_directories(mppi_costmap_inbox PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mppi_costmap_inbox PUBLIC mppi_core)
set_target_properties(mppi_costmap_inbox PROPERTIES POSITION_INDEPENDENT_CODE ON)
mppi_add_plugin(mppi_map_source_nav2_costmap SOURCES nav2_costmap.cpp LIBRARIES mppi_dds mppi_costmap_inbox)

# `path` reference provider: a path of poses to follow, with progress along it.
add_library(mppi_reference_path_objs OBJECT path_follower.cpp)
target_link_libraries(mppi_reference_path_objs PUBLIC mppi_core PRIVATE fmt::fmt)
target_include_directories(mppi_reference_path_objs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(mppi_reference_path_objs PROPERTIES POSITION_INDEPENDENT_CODE ON
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
mppi_add_plugin(mppi_reference_path SOURCES plugin.cpp $<TARGET_OBJECTS:mppi_reference_path_objs>
                LIBRARIES fmt::fmt)
target_include_directories(mppi_reference_path PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

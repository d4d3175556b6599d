# `goal_sequence` reference provider: the mission's goals in order.
add_library(mppi_reference_goal_sequence_objs OBJECT goal_sequence.cpp)
target_link_libraries(mppi_reference_goal_sequence_objs PUBLIC mppi_core PRIVATE fmt::fmt)
target_include_directories(mppi_reference_goal_sequence_objs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(mppi_reference_goal_sequence_objs PROPERTIES POSITION_INDEPENDENT_CODE ON
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
mppi_add_plugin(mppi_reference_goal_sequence SOURCES plugin.cpp
                $<TARGET_OBJECTS:mppi_reference_goal_sequence_objs> LIBRARIES fmt::fmt)
target_include_directories(mppi_reference_goal_sequence PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# `global_planner` reference provider: A* / Theta* paths on the inflated costmap
# of the pipeline's map (libs/costmap2d), replanned on map changes and stalls.
mppi_add_plugin(mppi_reference_global_planner SOURCES global_planner.cpp EXPORT_SOURCES plugin.cpp
                LIBRARIES mppi::costmap2d fmt::fmt)

if(MPPI_BUILD_TESTS)
  mppi_add_test(test_global_planner SOURCES tests/test_global_planner.cpp
                LIBRARIES mppi_reference_global_planner_objs LABELS reference unit)
endif()

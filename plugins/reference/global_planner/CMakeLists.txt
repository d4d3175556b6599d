# `global_planner` reference provider: A* / Theta* paths on the inflated costmap
# of the pipeline's map (libs/costmap2d), replanned on map changes and stalls.
mppi_add_plugin(mppi_reference_global_planner SOURCES global_planner.cpp hybrid_astar.cpp EXPORT_SOURCES plugin.cpp
                LIBRARIES mppi::costmap2d fmt::fmt)

if(MPPI_BUILD_TESTS)
  mppi_add_test(test_global_planner SOURCES tests/test_global_planner.cpp
                LIBRARIES mppi_reference_global_planner_objs LABELS reference unit)
endif()

if(MPPI_BUILD_TESTS)
  # The planner in a full pipeline from YAML text (ground_world, ground_truth, ground_sim, the
  # ground critics), through the plugins this build made.
  mppi_add_test(test_global_planner_pipeline SOURCES tests/test_global_planner_pipeline.cpp
                LIBRARIES mppi_reference_global_planner_objs mppi_map_source_ground_objs
                LABELS reference integration)
  add_dependencies(test_global_planner_pipeline mppi_reference_global_planner mppi_map_source_ground
                   mppi_dynamics_ground mppi_cost_ground_critics mppi_cost_costmap_obstacles
                   mppi_transport_ground_sim mppi_sampler_gaussian mppi_map_source_basic
                   mppi_smoother_savitzky_golay)
endif()

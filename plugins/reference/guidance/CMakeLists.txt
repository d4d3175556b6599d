# `guidance` reference provider: a global path through the controller's 3D map
# (libs/gridsearch), a carrot along it, stall detection and recoveries.
# GoalSequence (goal order, landing leg) comes from goal_sequence's sources.
mppi_add_plugin(mppi_reference_guidance
                SOURCES guidance.cpp voxel_planner.cpp ${CMAKE_CURRENT_SOURCE_DIR}/../goal_sequence/goal_sequence.cpp
                EXPORT_SOURCES plugin.cpp
                LIBRARIES mppi::gridsearch fmt::fmt)
target_include_directories(mppi_reference_guidance_objs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../goal_sequence)

if(MPPI_BUILD_TESTS)
  mppi_add_test(test_guidance SOURCES tests/test_guidance.cpp LIBRARIES mppi_reference_guidance_objs
                LABELS reference unit)
endif()

if(MPPI_BUILD_TESTS)
  # In a full quadrotor pipeline from YAML text, through the plugins this build made.
  mppi_add_test(test_guidance_pipeline SOURCES tests/test_guidance_pipeline.cpp LABELS reference integration)
  add_dependencies(test_guidance_pipeline mppi_reference_guidance mppi_dynamics_quadrotor mppi_sampler_gaussian
                   mppi_cost_quadrotor_navigation mppi_map_source_forest mppi_map_source_basic mppi_transport_simulator)
endif()

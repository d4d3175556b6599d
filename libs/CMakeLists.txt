# Libraries that plugins and apps share (never the core's business):
#   mppi_quadrotor_model  header-only quadrotor model math (dynamics, cost, simulators, CUDA kernels)
#   mppi_world            exact world geometry and mission completion scoring (map sources, simulators)
add_library(mppi_quadrotor_model INTERFACE)
add_library(mppi::quadrotor_model ALIAS mppi_quadrotor_model)
target_include_directories(mppi_quadrotor_model INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/quadrotor_model/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(mppi_quadrotor_model PROPERTIES EXPORT_NAME quadrotor_model)

add_library(mppi_world STATIC world/src/world.cpp)
add_library(mppi::world ALIAS mppi_world)
target_include_directories(mppi_world PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/world/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(mppi_world PUBLIC mppi_core)
set_target_properties(mppi_world PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME world
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)

install(TARGETS mppi_quadrotor_model mppi_world EXPORT mppiTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY quadrotor_model/include/mppi world/include/mppi DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

add_subdirectory(ground_world)  # mppi_ground_world: exact 2D worlds, forests, 2D LiDAR (docs/ground_world.md)
add_subdirectory(gridsearch)   # mppi_gridsearch: header-only A*/Theta* search shared by the 2D and 3D planners
add_subdirectory(costmap2d)    # mppi_costmap2d: Nav2 costmap values, map_server maps, inflation, footprints, A*/Theta* (docs/ground_maps.md)
add_subdirectory(ground_model)  # mppi_ground_model: header-only ground-robot motion models
add_subdirectory(tf_buffer)     # mppi_tf_buffer: tf2-style transform buffer (/tf, /tf_static), no ROS needed

# mppi_dds  DDS participants shared per process and domain, wire conversions, both halves of the
#           lock-step protocol (the dds transport, mppi_sim, the DDS tests); needs Fast DDS
if(MPPI_WITH_DDS)
  add_subdirectory(dds)
endif()

# mppi_px4  PX4 frames, limits and normalised setpoints, Offboard logic of both sides (docs/px4.md)
add_subdirectory(px4)
add_subdirectory(mcap)        # mppi_mcap: MCAP file writer (docs/observability.md)
add_subdirectory(foxglove_ws) # mppi_foxglove_ws: Foxglove WebSocket server (docs/observability.md)
add_subdirectory(run_record)  # mppi_run_record: a run as ROS 2 messages, MCAP recording (docs/observability.md)

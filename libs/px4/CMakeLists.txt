# mppi_px4: PX4's frame conventions (NED/FRD <-> ENU/FLU, w-first quaternions,
# microsecond stamps), the vehicle's limits and PX4's normalised setpoints,
# and both sides of Offboard control as logic without DDS (the controller's:
# heartbeat, setpoint gate, fallbacks, vehicle commands; the vehicle's as
# mppi_sim --px4 plays it). docs/px4.md.
add_library(mppi_px4 STATIC src/frames.cpp src/setpoints.cpp src/offboard.cpp src/vehicle.cpp)
add_library(mppi::px4 ALIAS mppi_px4)
target_include_directories(mppi_px4 PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mppi_px4 PUBLIC mppi_core PRIVATE Eigen3::Eigen)
set_target_properties(mppi_px4 PROPERTIES POSITION_INDEPENDENT_CODE ON)

if(MPPI_BUILD_TESTS)
  # The limits are checked on the quadrotor dynamics (its objects, as its own test links them).
  mppi_add_test(test_px4_frames SOURCES tests/test_px4_frames.cpp LIBRARIES mppi_px4 LABELS px4 unit)
  target_link_libraries(test_px4_frames PRIVATE mppi_dynamics_quadrotor_objs)  # defined later (plugins/)
  target_include_directories(test_px4_frames PRIVATE ${CMAKE_SOURCE_DIR}/plugins/dynamics/quadrotor)
  mppi_add_test(test_px4_offboard SOURCES tests/test_px4_offboard.cpp LIBRARIES mppi_px4 LABELS px4 unit)
endif()

# mppi_px4_dds: px4_msgs on the wire (generated from idl/px4_msgs) <-> mppi_px4's structs, and
# the PX4 side of mppi_sim --px4 (the vehicle on DDS, in lock-step). Used by the px4 transport and mppi_sim.
if(MPPI_WITH_DDS)
  add_library(mppi_px4_dds STATIC src/wire.cpp src/sim_link.cpp)
  target_link_libraries(mppi_px4_dds PUBLIC mppi_px4 mppi_dds PRIVATE fmt::fmt)
  set_target_properties(mppi_px4_dds PROPERTIES POSITION_INDEPENDENT_CODE ON)
endif()

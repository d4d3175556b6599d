# The PX4 reception paths (code under test: libs/px4, the px4 transport's and
# mppi_sim --px4's inputs): px4_msgs payloads -> generated deserialize ->
# mppi_px4's frame conversions and Offboard logic. Needs Fast DDS.
if(COMMAND mppi_add_fuzzer AND MPPI_WITH_DDS AND TARGET mppi_dds)
  set(_g ${CMAKE_BINARY_DIR}/idl/gen)
  set(_px4_gen "")
  foreach(_t VehicleOdometry VehicleStatus VehicleCommandAck OffboardControlMode VehicleThrustSetpoint
             ActuatorMotors VehicleCommand)
    list(APPEND _px4_gen ${_g}/px4_msgs/msg/${_t}.cxx ${_g}/px4_msgs/msg/${_t}PubSubTypes.cxx)
  endforeach()
  set(_px4_src ${CMAKE_SOURCE_DIR}/libs/px4/src)
  mppi_add_fuzzer(fuzz_px4 SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz_px4.cpp
    INSTRUMENT ${_px4_gen} ${_px4_src}/frames.cpp ${_px4_src}/offboard.cpp ${_px4_src}/vehicle.cpp
               ${_px4_src}/setpoints.cpp ${_px4_src}/wire.cpp
    LIBRARIES mppi_dds
    CORPUS ${CMAKE_CURRENT_LIST_DIR}/corpus/px4 RUNS 200000 MAX_LEN 1024 TEST_NAME px4_decoder)
  target_link_libraries(fuzz_px4_replay PRIVATE mppi_px4_dds)
  if(TARGET fuzz_px4)
    set_source_files_properties(${_px4_gen} PROPERTIES COMPILE_OPTIONS -w)
    target_include_directories(fuzz_px4 PRIVATE ${CMAKE_SOURCE_DIR}/libs/px4/include)
    target_link_libraries(fuzz_px4 PRIVATE Eigen3::Eigen)
  endif()
endif()

# The ROS 2 service requests a node answers (the code under test: libs/dds
# ros2_parameters.cpp, ros2_lifecycle.cpp, ros2_follow_path.cpp): request payloads
# -> generated deserialize -> the parameter and lifecycle handlers and the
# follow_path goal check. Needs Fast DDS.
# The generated deserializers of the request types and the handlers are
# compiled into the libFuzzer binary (coverage-instrumented).
if(COMMAND mppi_add_fuzzer AND MPPI_WITH_DDS AND TARGET mppi_dds)
  set(_g ${CMAKE_BINARY_DIR}/idl/gen)
  set(_ros2_gen "")
  foreach(_t rcl_interfaces/srv/ListParameters rcl_interfaces/srv/DescribeParameters rcl_interfaces/srv/GetParameters
             rcl_interfaces/srv/GetParameterTypes rcl_interfaces/srv/SetParameters
             rcl_interfaces/srv/SetParametersAtomically rcl_interfaces/msg/Parameter rcl_interfaces/msg/ParameterValue
             lifecycle_msgs/srv/ChangeState lifecycle_msgs/srv/GetState lifecycle_msgs/srv/GetAvailableStates
             lifecycle_msgs/srv/GetAvailableTransitions lifecycle_msgs/msg/Transition
             nav2_msgs/action/FollowPath action_msgs/srv/CancelGoal nav_msgs/msg/Path)
    list(APPEND _ros2_gen ${_g}/${_t}.cxx ${_g}/${_t}PubSubTypes.cxx)
  endforeach()
  set(_ros2_src ${CMAKE_SOURCE_DIR}/libs/dds/src/ros2_parameters.cpp ${CMAKE_SOURCE_DIR}/libs/dds/src/ros2_lifecycle.cpp
    ${CMAKE_SOURCE_DIR}/libs/dds/src/ros2_follow_path.cpp)
  mppi_add_fuzzer(fuzz_ros2_requests SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz_ros2_requests.cpp
    INSTRUMENT ${_ros2_gen} ${_ros2_src}
    LIBRARIES mppi_dds fmt::fmt
    CORPUS ${CMAKE_CURRENT_LIST_DIR}/corpus/ros2_requests RUNS 100000 MAX_LEN 4096 TEST_NAME ros2_requests)
  target_link_libraries(fuzz_ros2_requests_replay PRIVATE mppi_dds)
  if(TARGET fuzz_ros2_requests)
    set_source_files_properties(${_ros2_gen} PROPERTIES COMPILE_OPTIONS -w)
  endif()
endif()

# Nav2's inputs (owner: nav2if): Costmap / CostmapUpdate / OccupancyGrid into the nav2_costmap
# map source's inbox, TFMessage into the transform buffer, Path through the path checks. The
# checks (costmap_inbox.cpp, tf_buffer.cpp, nav2_io.cpp) and the generated deserializers are
# compiled into the libFuzzer binary (instrumented); mppi_dds provides the rest.
if(COMMAND mppi_add_fuzzer AND MPPI_WITH_DDS AND TARGET mppi_dds)
  set(_g ${CMAKE_BINARY_DIR}/idl/gen)
  set(_nav2_gen "")
  foreach(_t nav2_msgs/msg/Costmap nav2_msgs/msg/CostmapMetaData nav2_msgs/msg/CostmapUpdate
             nav_msgs/msg/OccupancyGrid nav_msgs/msg/MapMetaData tf2_msgs/msg/TFMessage nav_msgs/msg/Path)
    list(APPEND _nav2_gen ${_g}/${_t}.cxx ${_g}/${_t}PubSubTypes.cxx)
  endforeach()
  set(_nav2_checks ${CMAKE_SOURCE_DIR}/plugins/map_source/nav2_costmap/costmap_inbox.cpp
                   ${CMAKE_SOURCE_DIR}/libs/tf_buffer/src/tf_buffer.cpp
                   ${CMAKE_SOURCE_DIR}/plugins/transport/dds/nav2_io.cpp)
  mppi_add_fuzzer(fuzz_nav2 SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz_nav2.cpp ${_nav2_checks}
    INSTRUMENT ${_nav2_gen}
    LIBRARIES mppi_dds
    CORPUS ${CMAKE_CURRENT_LIST_DIR}/corpus/nav2 RUNS 100000 MAX_LEN 2048 TEST_NAME nav2_inputs)
  foreach(_t fuzz_nav2_replay fuzz_nav2)
    if(TARGET ${_t})
      target_link_libraries(${_t} PRIVATE mppi_dds mppi_core)
      target_include_directories(${_t} PRIVATE ${CMAKE_SOURCE_DIR}/plugins/map_source/nav2_costmap
                                 ${CMAKE_SOURCE_DIR}/plugins/transport/dds ${CMAKE_SOURCE_DIR}/libs/tf_buffer/include)
    endif()
  endforeach()
  if(TARGET fuzz_nav2)
    set_source_files_properties(${_nav2_gen} PROPERTIES COMPILE_OPTIONS -w)
  endif()
endif()

# The DDS reception path (owner of the target: hard; the code under test:
# dds): sample payloads -> generated deserialize -> mppi/dds/wire.hpp conversions
# and checks. Needs the Fast DDS build (MPPI_WITH_DDS). The generated
# deserializers of the subscribed types are compiled into the libFuzzer binary
# (coverage-instrumented); mppi_dds provides the conversions.
# Every build with Fast DDS gets fuzz_dds_replay and the ctest fuzz_dds_corpus
# (the corpus holds the input that crashed before SafePubSubType).
if(COMMAND mppi_add_fuzzer AND MPPI_WITH_DDS AND TARGET mppi_dds)
  set(_g ${CMAKE_BINARY_DIR}/idl/gen)
  set(_dds_gen "")
  foreach(_t nav_msgs/msg/Odometry geometry_msgs/msg/PoseStamped rosgraph_msgs/msg/Clock
             sensor_msgs/msg/PointCloud2 diagnostic_msgs/msg/DiagnosticArray)
    list(APPEND _dds_gen ${_g}/${_t}.cxx ${_g}/${_t}PubSubTypes.cxx)
  endforeach()
  mppi_add_fuzzer(fuzz_dds SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz_dds.cpp
    INSTRUMENT ${_dds_gen}
    LIBRARIES mppi_dds
    CORPUS ${CMAKE_CURRENT_LIST_DIR}/corpus/dds RUNS 200000 MAX_LEN 2048 TEST_NAME dds_decoder)
  target_link_libraries(fuzz_dds_replay PRIVATE mppi_dds)
  if(TARGET fuzz_dds)
    set_source_files_properties(${_dds_gen} PROPERTIES COMPILE_OPTIONS -w)
  endif()
endif()

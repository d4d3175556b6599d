# mppi_tf_buffer  a transform buffer with tf2's semantics (bounded time, slerp
#                 interpolation, chains such as map -> odom -> base_link,
#                 staleness), no ROS or DDS dependency: the dds transport and
#                 map sources feed it from /tf and /tf_static.
add_library(mppi_tf_buffer STATIC src/tf_buffer.cpp)
add_library(mppi::tf_buffer ALIAS mppi_tf_buffer)
target_include_directories(mppi_tf_buffer PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
set_target_properties(mppi_tf_buffer PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME tf_buffer
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
install(TARGETS mppi_tf_buffer EXPORT mppiTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/mppi DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

if(MPPI_BUILD_TESTS)
  mppi_add_test(test_tf_buffer SOURCES tests/test_tf_buffer.cpp LIBRARIES mppi_tf_buffer LABELS unit)
endif()

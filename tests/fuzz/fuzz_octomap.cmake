# The OctoMap .bt reader of the grid_file map source (plugins/map_source/basic):
# the iterative stream check, then liboctomap's reader on what it accepts.
if(COMMAND mppi_add_fuzzer)
  set(_om_dir ${CMAKE_SOURCE_DIR}/plugins/map_source/basic)
  set(_om_libs fmt::fmt)
  if(octomap_FOUND)
    list(APPEND _om_libs ${OCTOMAP_LIBRARIES})
  endif()
  mppi_add_fuzzer(fuzz_octomap SOURCES ${CMAKE_CURRENT_LIST_DIR}/fuzz_octomap.cpp ${_om_dir}/octomap_stream.cpp
    LIBRARIES ${_om_libs}
    CORPUS ${CMAKE_CURRENT_LIST_DIR}/corpus/octomap RUNS 200000 MAX_LEN 4096 TEST_NAME octomap_reader)
  foreach(_t fuzz_octomap fuzz_octomap_replay)
    if(TARGET ${_t})
      target_include_directories(${_t} PRIVATE ${_om_dir})
      if(octomap_FOUND)
        target_compile_definitions(${_t} PRIVATE MPPI_MAPS_WITH_OCTOMAP=1)
        target_include_directories(${_t} SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
      endif()
    endif()
  endforeach()
endif()

# An out-of-tree plugin: a separate CMake project built by a test against the
# installed package (this build installed into a staging prefix first;
# find_package(mppi) there), then loaded by path.
set(_oot_bin ${CMAKE_CURRENT_BINARY_DIR}/project-build)
add_test(NAME out_of_tree.build_plugin
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_CURRENT_SOURCE_DIR}/project -DBIN=${_oot_bin}
          -DMPPI_BUILD=${CMAKE_BINARY_DIR} -DGENERATOR=${CMAKE_GENERATOR}
          -DCXX=${CMAKE_CXX_COMPILER} -DBUILD_TYPE=${CMAKE_BUILD_TYPE}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/build_project.cmake)
set_tests_properties(out_of_tree.build_plugin PROPERTIES FIXTURES_SETUP mppi_oot_plugin
  LABELS out_of_tree TIMEOUT 300)

mppi_add_test(test_out_of_tree SOURCES test_out_of_tree.cpp LABELS out_of_tree
  PROPERTIES FIXTURES_REQUIRED mppi_oot_plugin)
target_compile_definitions(test_out_of_tree PRIVATE
  MPPI_OOT_PLUGIN="${_oot_bin}/liboot_linear_cost.so"
  MPPI_OOT_PLANAR="${_oot_bin}/liboot_planar_robot.so"
  MPPI_OOT_INSTALLED_DIR="${_oot_bin}/stage/${MPPI_PLUGIN_INSTALL_DIR}")

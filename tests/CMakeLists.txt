# Cross-plugin, core and integration tests, one folder each; every plugin
# registers its own tests from its folder (plugins/<kind>/<name>/tests/).
# mppi_add_test(): cmake/MppiTesting.cmake.
file(GLOB MPPI_TEST_DIRS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT MPPI_TEST_DIRS)
foreach(dir ${MPPI_TEST_DIRS})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# Test helpers, included by the top-level CMakeLists when MPPI_BUILD_TESTS is
# on, before the plugin folders (each registers its own tests) and tests/.
include_guard(GLOBAL)
find_package(GTest REQUIRED)
include(GoogleTest)

# mppi_add_test(<name> SOURCES <files...> [LIBRARIES <libs...>] [LABELS <labels...>]
#               [PROPERTIES <ctest properties...>])
# One GoogleTest executable build/tests/<name>, each TEST registered with
# ctest. Include roots: core/src and tests/ (tests/common/...); compiled with
# MPPI_TEST_SOURCE_DIR (the repository root) and MPPI_TEST_BINARY_DIR (the
# build tree). A plugin's tests link its object library (<target>_objs).
function(mppi_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBRARIES;LABELS;PROPERTIES" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE mppi_core GTest::gtest GTest::gtest_main ${T_LIBRARIES})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/core/src ${CMAKE_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    MPPI_TEST_SOURCE_DIR="${CMAKE_SOURCE_DIR}" MPPI_TEST_BINARY_DIR="${CMAKE_BINARY_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  set(_props "")
  if(T_PROPERTIES)
    set(_props PROPERTIES ${T_PROPERTIES})
  endif()
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
    TEST_LIST ${name}_TESTS ${_props}
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  # Labels are a list: gtest_discover_tests' PROPERTIES would flatten "a;b" into
  # "LABELS a b" (b taken for a property name). Set them after discovery instead.
  if(T_LABELS)
    set(_inc ${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake)
    file(WRITE ${_inc} "if(DEFINED ${name}_TESTS)\n  set_tests_properties(\${${name}_TESTS} PROPERTIES LABELS \"${T_LABELS}\")\nendif()\n")
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${_inc})
  endif()
endfunction()

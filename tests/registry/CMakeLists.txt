# Registry tests: real libraries (good and broken), each in its own folder
# under plugins/ so that every test controls the search path itself.
set(_reg_plugins ${CMAKE_CURRENT_BINARY_DIR}/plugins)
set(_reg_libs "")

function(_reg_lib target dir)
  mppi_add_plugin(${target} SOURCES ${ARGN} OUTPUT_DIRECTORY ${_reg_plugins}/${dir} NO_INSTALL)
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/libs)
  set(_reg_libs ${_reg_libs} ${target} PARENT_SCOPE)
endfunction()

_reg_lib(test_reg_good good libs/good.cpp)
_reg_lib(test_reg_shadow_high shadow_high libs/shadow.cpp)
target_compile_definitions(test_reg_shadow_high PRIVATE MPPI_TEST_SHADOW_VALUE=2.f
                           MPPI_TEST_SHADOW_VERSION="2.0.0")
_reg_lib(test_reg_shadow_low shadow_low libs/shadow.cpp)
target_compile_definitions(test_reg_shadow_low PRIVATE MPPI_TEST_SHADOW_VALUE=1.f
                           MPPI_TEST_SHADOW_VERSION="1.0.0")
_reg_lib(test_reg_dup_a dup libs/duplicate.cpp)
_reg_lib(test_reg_dup_b dup libs/duplicate.cpp)
_reg_lib(test_reg_unresolved unresolved libs/unresolved.cpp)
# Links although a symbol is missing; dlopen(RTLD_NOW) then fails.
target_link_options(test_reg_unresolved PRIVATE -Wl,--unresolved-symbols=ignore-all)
_reg_lib(test_reg_abi abi libs/abi_mismatch.cpp)
_reg_lib(test_reg_eigen eigen libs/eigen_mismatch.cpp)
_reg_lib(test_reg_factories factories libs/factories.cpp)
_reg_lib(test_reg_lifetime lifetime libs/lifetime.cpp)
# The same plugin with the manifest's CUDA flag (no CUDA code needed for the registry's rule).
_reg_lib(test_reg_lifetime_cuda lifetime_cuda libs/lifetime.cpp)
target_compile_definitions(test_reg_lifetime_cuda PRIVATE MPPI_PLUGIN_HAS_CUDA)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # Without STB_GNU_UNIQUE symbols dlclose() really unloads the library.
  target_compile_options(test_reg_lifetime PRIVATE -fno-gnu-unique)
  target_compile_options(test_reg_lifetime_cuda PRIVATE -fno-gnu-unique)
endif()

# A shared library without a manifest, and a text file named like a library.
add_library(test_reg_plain SHARED libs/plain.c)
set_target_properties(test_reg_plain PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${_reg_plugins}/junk)
file(MAKE_DIRECTORY ${_reg_plugins}/junk)
file(WRITE ${_reg_plugins}/junk/libbroken.so "this is a text file, not a shared library\n")
file(WRITE ${_reg_plugins}/junk/README.txt "not a library name: never read\n")
list(APPEND _reg_libs test_reg_plain)

mppi_add_test(test_registry SOURCES test_registry.cpp test_manifest_reader.cpp
  LABELS registry)
target_compile_definitions(test_registry PRIVATE MPPI_REG_TEST_PLUGINS="${_reg_plugins}")
target_link_libraries(test_registry PRIVATE ${CMAKE_DL_LIBS})
add_dependencies(test_registry ${_reg_libs})
foreach(_p mppi_map_source_empty mppi_transport_model_sim)
  if(TARGET ${_p})
    add_dependencies(test_registry ${_p})
  endif()
endforeach()

mppi_add_test(test_toy_plugins SOURCES test_toy_plugins.cpp LABELS registry)
foreach(_p mppi_map_source_empty mppi_transport_model_sim)
  add_dependencies(test_toy_plugins ${_p})
endforeach()

if(TARGET mppi_plugins)
  mppi_add_test(test_mppi_plugins SOURCES test_mppi_plugins.cpp LIBRARIES nlohmann_json::nlohmann_json
    LABELS registry)
  target_compile_definitions(test_mppi_plugins PRIVATE MPPI_REG_TEST_PLUGINS="${_reg_plugins}"
                             MPPI_PLUGINS_EXE="$<TARGET_FILE:mppi_plugins>")
  add_dependencies(test_mppi_plugins mppi_plugins ${_reg_libs})
endif()

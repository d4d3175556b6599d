# mppi_add_plugin(<target> SOURCES <files...> [CUDA_SOURCES <files...>]
#                 [LIBRARIES <libs...>] [OUTPUT_DIRECTORY <dir>] [NO_INSTALL])
#
# Builds a plugin library with the flags its ABI requires (C++17, the
# project's EIGEN_MAX_ALIGN_BYTES, hidden visibility, position independent
# code), links mppi::core, places it where the registry looks (the build
# tree's lib/mppi/plugins, or OUTPUT_DIRECTORY) and installs it to
# lib/mppi/plugins. Export each plugin in its sources with MPPI_EXPORT_PLUGIN.
# CUDA_SOURCES are compiled only when the CUDA language is enabled; the
# library then defines MPPI_PLUGIN_HAS_CUDA and links the shared CUDA runtime.
include_guard(GLOBAL)

function(mppi_add_plugin target)
  cmake_parse_arguments(P "NO_INSTALL" "OUTPUT_DIRECTORY" "SOURCES;CUDA_SOURCES;LIBRARIES" ${ARGN})
  if(NOT P_SOURCES)
    message(FATAL_ERROR "mppi_add_plugin(${target}): SOURCES is required")
  endif()
  set(_srcs ${P_SOURCES})
  get_property(_langs GLOBAL PROPERTY ENABLED_LANGUAGES)
  set(_has_cuda OFF)
  if(P_CUDA_SOURCES AND "CUDA" IN_LIST _langs)
    list(APPEND _srcs ${P_CUDA_SOURCES})
    set(_has_cuda ON)
  endif()
  add_library(${target} MODULE ${_srcs})
  if(TARGET mppi_core)
    target_link_libraries(${target} PRIVATE mppi_core ${P_LIBRARIES})
  else()
    target_link_libraries(${target} PRIVATE mppi::core ${P_LIBRARIES})
  endif()
  if(NOT DEFINED MPPI_EIGEN_MAX_ALIGN_BYTES)
    set(MPPI_EIGEN_MAX_ALIGN_BYTES 16)
  endif()
  target_compile_definitions(${target} PRIVATE EIGEN_MAX_ALIGN_BYTES=${MPPI_EIGEN_MAX_ALIGN_BYTES})
  target_compile_features(${target} PRIVATE cxx_std_17)
  set_target_properties(${target} PROPERTIES PREFIX "lib" CXX_VISIBILITY_PRESET hidden
                        CUDA_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
                        POSITION_INDEPENDENT_CODE ON)
  if(_has_cuda)
    target_compile_definitions(${target} PRIVATE MPPI_PLUGIN_HAS_CUDA=1)
    set_target_properties(${target} PROPERTIES CUDA_RUNTIME_LIBRARY Shared CUDA_SEPARABLE_COMPILATION OFF)
    target_link_libraries(${target} PRIVATE CUDA::cudart)
  endif()
  if(P_OUTPUT_DIRECTORY)
    set(_out ${P_OUTPUT_DIRECTORY})
  elseif(DEFINED MPPI_PLUGIN_OUTPUT_DIR)
    set(_out ${MPPI_PLUGIN_OUTPUT_DIR})
  else()
    set(_out ${CMAKE_CURRENT_BINARY_DIR})
  endif()
  set_target_properties(${target} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${_out})
  if(NOT P_NO_INSTALL)
    if(NOT DEFINED MPPI_PLUGIN_INSTALL_DIR)
      set(MPPI_PLUGIN_INSTALL_DIR lib/mppi/plugins)
    endif()
    install(TARGETS ${target} LIBRARY DESTINATION ${MPPI_PLUGIN_INSTALL_DIR})
  endif()
endfunction()

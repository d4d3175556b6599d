# mppi_add_plugin(<target> SOURCES <files...> [EXPORT_SOURCES <files...>]
#                 [CUDA_SOURCES <files...>] [LIBRARIES <libs...>]
#                 [OUTPUT_DIRECTORY <dir>] [NO_INSTALL])
#
# Builds a plugin library with the flags its ABI requires (C++17, the
# project's EIGEN_MAX_ALIGN_BYTES, hidden visibility, position independent
# code), links mppi::core, places it where the registry looks (the build
# tree's lib/mppi/plugins, or OUTPUT_DIRECTORY) and installs it to
# lib/mppi/plugins. Export each plugin with MPPI_EXPORT_PLUGIN. The global
# property MPPI_PLUGIN_LIBRARY_FILES lists every plugin library's path.
# CUDA_SOURCES are compiled only when the CUDA language is enabled; the
# library then defines MPPI_PLUGIN_HAS_CUDA and links the shared CUDA runtime.
#
# Without EXPORT_SOURCES, the MODULE <target> is compiled from SOURCES (and
# CUDA_SOURCES); MPPI_EXPORT_PLUGIN sits in one of them.
#
# With EXPORT_SOURCES (the files that hold MPPI_EXPORT_PLUGIN, nothing else),
# the implementation is an OBJECT library <target>_objs compiled once from
# SOURCES (and CUDA_SOURCES) with the same flags, and the MODULE <target> is
# EXPORT_SOURCES plus those objects. <target>_objs carries what its users need
# as usage requirements: mppi::core, LIBRARIES, the ABI definitions
# (EIGEN_MAX_ALIGN_BYTES, MPPI_PLUGIN_HAS_CUDA) and the calling folder as an
# include directory; a test links <target>_objs to construct the plugin's
# classes directly. Compile options of the implementation go on
# <target>_objs.
include_guard(GLOBAL)

# The ABI flags of a plugin library or of its object library.
function(_mppi_plugin_abi target scope)
  if(NOT DEFINED MPPI_EIGEN_MAX_ALIGN_BYTES)
    set(MPPI_EIGEN_MAX_ALIGN_BYTES 16)
  endif()
  target_compile_definitions(${target} ${scope} EIGEN_MAX_ALIGN_BYTES=${MPPI_EIGEN_MAX_ALIGN_BYTES})
  target_compile_features(${target} ${scope} cxx_std_17)
  set_target_properties(${target} PROPERTIES CXX_VISIBILITY_PRESET hidden CUDA_VISIBILITY_PRESET hidden
                        VISIBILITY_INLINES_HIDDEN ON POSITION_INDEPENDENT_CODE ON)
endfunction()

# The CUDA side of a library with CUDA sources.
function(_mppi_plugin_cuda target scope)
  target_compile_definitions(${target} ${scope} MPPI_PLUGIN_HAS_CUDA=1)
  set_target_properties(${target} PROPERTIES CUDA_RUNTIME_LIBRARY Shared CUDA_SEPARABLE_COMPILATION OFF)
  target_link_libraries(${target} ${scope} CUDA::cudart)
endfunction()

function(mppi_add_plugin target)
  cmake_parse_arguments(P "NO_INSTALL" "OUTPUT_DIRECTORY" "SOURCES;EXPORT_SOURCES;CUDA_SOURCES;LIBRARIES" ${ARGN})
  if(NOT P_SOURCES)
    message(FATAL_ERROR "mppi_add_plugin(${target}): SOURCES is required")
  endif()
  if(TARGET mppi_core)
    set(_core mppi_core)
  else()
    set(_core mppi::core)
  endif()
  set(_srcs ${P_SOURCES})
  get_property(_langs GLOBAL PROPERTY ENABLED_LANGUAGES)
  set(_has_cuda OFF)
  if(P_CUDA_SOURCES AND "CUDA" IN_LIST _langs)
    list(APPEND _srcs ${P_CUDA_SOURCES})
    set(_has_cuda ON)
  endif()

  if(P_EXPORT_SOURCES)
    set(_objs ${target}_objs)
    add_library(${_objs} OBJECT ${_srcs})
    _mppi_plugin_abi(${_objs} PUBLIC)
    target_include_directories(${_objs} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(${_objs} PUBLIC ${_core} ${P_LIBRARIES})
    if(_has_cuda)
      _mppi_plugin_cuda(${_objs} PUBLIC)
    endif()
    add_library(${target} MODULE ${P_EXPORT_SOURCES})
    target_link_libraries(${target} PRIVATE ${_objs})
    _mppi_plugin_abi(${target} PRIVATE)
    if(_has_cuda)
      set_target_properties(${target} PROPERTIES CUDA_RUNTIME_LIBRARY Shared)
    endif()
  else()
    add_library(${target} MODULE ${_srcs})
    target_link_libraries(${target} PRIVATE ${_core} ${P_LIBRARIES})
    _mppi_plugin_abi(${target} PRIVATE)
    if(_has_cuda)
      _mppi_plugin_cuda(${target} PRIVATE)
    endif()
  endif()
  set_target_properties(${target} PROPERTIES PREFIX "lib")

  if(P_OUTPUT_DIRECTORY)
    set(_out ${P_OUTPUT_DIRECTORY})
  elseif(DEFINED MPPI_PLUGIN_OUTPUT_DIR)
    set(_out ${MPPI_PLUGIN_OUTPUT_DIR})
  else()
    set(_out ${CMAKE_CURRENT_BINARY_DIR})
  endif()
  set_target_properties(${target} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${_out})
  set_property(GLOBAL APPEND PROPERTY MPPI_PLUGIN_LIBRARY_FILES ${_out}/lib${target}.so)
  if(NOT P_NO_INSTALL)
    if(NOT DEFINED MPPI_PLUGIN_INSTALL_DIR)
      set(MPPI_PLUGIN_INSTALL_DIR lib/mppi/plugins)
    endif()
    install(TARGETS ${target} LIBRARY DESTINATION ${MPPI_PLUGIN_INSTALL_DIR})
  endif()
endfunction()

cmake_minimum_required(VERSION 3.25)
project(mppi VERSION 0.1.0 LANGUAGES C CXX DESCRIPTION "Model Predictive Path Integral control framework")

# ---- options ----------------------------------------------------------------
set(MPPI_CUDA "AUTO" CACHE STRING "Build the CUDA backend: AUTO (if nvcc is found), ON, OFF")
set_property(CACHE MPPI_CUDA PROPERTY STRINGS AUTO ON OFF)
set(MPPI_DDS "AUTO" CACHE STRING "Build the Fast DDS transport: AUTO, ON, OFF")
set_property(CACHE MPPI_DDS PROPERTY STRINGS AUTO ON OFF)
option(MPPI_BUILD_TESTS "Build the test suite" ON)
set(MPPI_SANITIZE "" CACHE STRING "Sanitizers: empty, 'address;undefined' or 'thread'")
option(MPPI_FUZZ "Build libFuzzer targets (clang only)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_program(MPPI_CCACHE ccache)
if(MPPI_CCACHE)
  set(CMAKE_C_COMPILER_LAUNCHER ${MPPI_CCACHE})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${MPPI_CCACHE})
  set(CMAKE_CUDA_COMPILER_LAUNCHER ${MPPI_CCACHE})
endif()

# Layout: build/bin, build/lib, build/lib/mppi/plugins
include(GNUInstallDirs)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(MPPI_PLUGIN_OUTPUT_DIR ${CMAKE_BINARY_DIR}/lib/mppi/plugins)
set(MPPI_PLUGIN_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/mppi/plugins)
set(CMAKE_BUILD_RPATH "${CMAKE_BINARY_DIR}/lib")
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR};$ORIGIN/../..")

# ---- CUDA -------------------------------------------------------------------
set(MPPI_WITH_CUDA OFF)
if(NOT MPPI_CUDA STREQUAL "OFF")
  if(NOT CMAKE_CUDA_COMPILER AND EXISTS /usr/local/cuda/bin/nvcc)
    set(CMAKE_CUDA_COMPILER /usr/local/cuda/bin/nvcc)
  endif()
  include(CheckLanguage)
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
      set(CMAKE_CUDA_ARCHITECTURES "90-real;90-virtual")
    endif()
    enable_language(CUDA)
    find_package(CUDAToolkit REQUIRED)
    set(CMAKE_CUDA_STANDARD 17)
    set(CMAKE_CUDA_RUNTIME_LIBRARY Shared)
    set(MPPI_WITH_CUDA ON)
  elseif(MPPI_CUDA STREQUAL "ON")
    message(FATAL_ERROR "MPPI_CUDA=ON but no CUDA compiler was found (looked for /usr/local/cuda/bin/nvcc)")
  endif()
endif()
message(STATUS "mppi: CUDA backend ${MPPI_WITH_CUDA}")

# ---- dependencies -----------------------------------------------------------
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(Threads REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(octomap QUIET)
find_path(RANDOM123_INCLUDE_DIR Random123/philox.h REQUIRED)

set(MPPI_WITH_DDS OFF)
if(NOT MPPI_DDS STREQUAL "OFF")
  find_package(fastcdr QUIET)
  find_package(fastrtps QUIET)
  find_program(MPPI_FASTDDSGEN fastddsgen)
  if(fastrtps_FOUND AND fastcdr_FOUND AND MPPI_FASTDDSGEN)
    set(MPPI_WITH_DDS ON)
  elseif(MPPI_DDS STREQUAL "ON")
    message(FATAL_ERROR "MPPI_DDS=ON but Fast DDS (libfastrtps-dev, fastddsgen) was not found")
  endif()
endif()
message(STATUS "mppi: DDS transport ${MPPI_WITH_DDS}")

# ---- project-wide flags -----------------------------------------------------
# Eigen's alignment is part of the plugin ABI (recorded in every manifest).
set(MPPI_EIGEN_MAX_ALIGN_BYTES 16)
add_compile_definitions(EIGEN_MAX_ALIGN_BYTES=${MPPI_EIGEN_MAX_ALIGN_BYTES} BOOST_DLL_USE_STD_FS)
add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-Wall> $<$<COMPILE_LANGUAGE:CXX>:-Wextra>
                    $<$<COMPILE_LANGUAGE:CXX>:-fno-math-errno>)

if(MPPI_SANITIZE)
  string(REPLACE ";" "," _san "${MPPI_SANITIZE}")
  add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-fsanitize=${_san}> $<$<COMPILE_LANGUAGE:CXX>:-fno-omit-frame-pointer>
                      $<$<COMPILE_LANGUAGE:CXX>:-fno-sanitize-recover=all>)
  add_link_options(-fsanitize=${_san})
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(MppiPlugin)

# Before the plugin folders: each registers its own tests with mppi_add_test().
if(MPPI_BUILD_TESTS)
  enable_testing()
  include(MppiTesting)
endif()

# ---- targets ----------------------------------------------------------------
add_subdirectory(core)
add_subdirectory(libs)
if(MPPI_WITH_DDS)
  add_subdirectory(idl)  # ROS 2 message types for the dds transport and mppi_sim
endif()

file(GLOB MPPI_PLUGIN_DIRS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/plugins/*/*)
list(SORT MPPI_PLUGIN_DIRS)
foreach(dir ${MPPI_PLUGIN_DIRS})
  if(EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

file(GLOB MPPI_APP_DIRS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/apps/*)
list(SORT MPPI_APP_DIRS)
foreach(dir ${MPPI_APP_DIRS})
  if(EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

if(MPPI_BUILD_TESTS)
  add_subdirectory(tests)
endif()

# The build tree's plugin folder holds the plugin libraries of this
# configuration only: a libmppi_*.so there that no target builds (a target
# renamed or removed, a plugin switched off) would still be found by the
# registry, and one exporting a plugin name that a built library exports too
# makes that name ambiguous.
get_property(_mppi_built GLOBAL PROPERTY MPPI_PLUGIN_LIBRARY_FILES)
file(GLOB _mppi_present ${MPPI_PLUGIN_OUTPUT_DIR}/libmppi_*.so)
foreach(_f ${_mppi_present})
  if(NOT _f IN_LIST _mppi_built)
    message(STATUS "mppi: removing ${_f}: no target of this configuration builds it")
    file(REMOVE ${_f})
  endif()
endforeach()

# ---- package for out-of-tree plugins -----------------------------------------
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/mppiConfig.cmake.in ${CMAKE_BINARY_DIR}/mppiConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mppi)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/mppiConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/mppiConfig.cmake ${CMAKE_BINARY_DIR}/mppiConfigVersion.cmake
              cmake/MppiPlugin.cmake DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mppi)
install(EXPORT mppiTargets NAMESPACE mppi:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/mppi)
export(EXPORT mppiTargets NAMESPACE mppi:: FILE ${CMAKE_BINARY_DIR}/mppiTargets.cmake)
file(COPY cmake/MppiPlugin.cmake DESTINATION ${CMAKE_BINARY_DIR})
install(DIRECTORY config/ DESTINATION ${CMAKE_INSTALL_DATADIR}/mppi/config)

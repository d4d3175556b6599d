# mppi_mcap  a small MCAP writer (chunks with CRC, message indexes, summary and
#            summary offsets, footer; zstd chunk compression with libzstd-dev).
#            Knows no message format: docs/observability.md.
add_library(mppi_mcap STATIC src/writer.cpp src/reader.cpp)
add_library(mppi::mcap ALIAS mppi_mcap)
target_include_directories(mppi_mcap PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
find_path(MPPI_ZSTD_INCLUDE_DIR zstd.h)
find_library(MPPI_ZSTD_LIBRARY zstd)
if(MPPI_ZSTD_INCLUDE_DIR AND MPPI_ZSTD_LIBRARY)
  target_include_directories(mppi_mcap SYSTEM PRIVATE ${MPPI_ZSTD_INCLUDE_DIR})
  target_link_libraries(mppi_mcap PRIVATE ${MPPI_ZSTD_LIBRARY})
  target_compile_definitions(mppi_mcap PRIVATE MPPI_MCAP_ZSTD=1)
  message(STATUS "mppi: MCAP zstd compression ON")
else()
  message(STATUS "mppi: MCAP zstd compression OFF (libzstd-dev not found)")
endif()
set_target_properties(mppi_mcap PROPERTIES POSITION_INDEPENDENT_CODE ON)

mppi_add_test(test_savitzky_golay
  SOURCES test_savitzky_golay.cpp ${CMAKE_SOURCE_DIR}/plugins/smoother/savitzky_golay/savitzky_golay.cpp
  LIBRARIES fmt::fmt
  LABELS smoother)
target_include_directories(test_savitzky_golay PRIVATE ${CMAKE_SOURCE_DIR}/plugins/smoother/savitzky_golay)

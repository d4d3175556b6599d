# `savitzky_golay` and `none` smoothers.
mppi_add_plugin(mppi_smoother_savitzky_golay SOURCES savitzky_golay.cpp EXPORT_SOURCES plugin.cpp
                CUDA_SOURCES savgol_cuda.cu LIBRARIES fmt::fmt)

if(MPPI_BUILD_TESTS)
  mppi_add_test(test_savitzky_golay SOURCES tests/test_savitzky_golay.cpp
                LIBRARIES mppi_smoother_savitzky_golay_objs LABELS smoother)
endif()

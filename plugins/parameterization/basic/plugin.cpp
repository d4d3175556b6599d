// Export of the `direct`, `smooth` and `spline` parameterisation plugins.
#include "parameterizations.hpp"
#include "mppi/abi.hpp"

MPPI_EXPORT_PLUGIN(mppi::plugins::DirectParameterization, kParameterization, direct, "1.0.0",
                   "theta = u: the optimizer samples the controls themselves (its own path, bit for bit)");
MPPI_EXPORT_PLUGIN(mppi::plugins::SmoothParameterization, kParameterization, smooth, "1.0.0",
                   "SMPPI: samples the control's rate of change, integrated from the last command, with an "
                   "action-smoothness cost");
MPPI_EXPORT_PLUGIN(mppi::plugins::SplineParameterization, kParameterization, spline, "1.0.0",
                   "knot values per channel, interpolated linearly or by a cubic Catmull-Rom spline");

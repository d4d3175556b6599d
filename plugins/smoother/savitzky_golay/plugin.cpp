// Export of the `savitzky_golay` and `none` smoother plugins.
#include "savitzky_golay.hpp"
#include "mppi/abi.hpp"

MPPI_EXPORT_PLUGIN(mppi::plugins::SavitzkyGolaySmoother, kSmoother, savitzky_golay, "1.0.0",
                   "Savitzky-Golay smoothing per control channel (window, order; mirror or history edges)");
MPPI_EXPORT_PLUGIN(mppi::plugins::NoSmoother, kSmoother, none, "1.0.0",
                   "No smoothing: the updated sequence is used as it is");

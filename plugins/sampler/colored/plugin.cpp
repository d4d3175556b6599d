// Export of the `colored` sampler plugin.
#include "colored_sampler.hpp"
#include "mppi/abi.hpp"

MPPI_EXPORT_PLUGIN(mppi::plugins::ColoredSampler, kSampler, colored, "1.0.0",
                   "power-law 1/f^beta noise along the horizon, one exponent per control (0 = white), "
                   "from Philox4x32-10");

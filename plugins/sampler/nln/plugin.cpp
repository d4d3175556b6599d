// Export of the `nln` sampler plugin.
#include "mppi/abi.hpp"
#include "nln_sampler.hpp"

MPPI_EXPORT_PLUGIN(mppi::plugins::NlnSampler, kSampler, nln, "1.0.0",
                   "normal-log-normal exploration noise (log-MPPI): sigma z1 exp(mu + s z2), from Philox4x32-10");

// Export of the `mixture` sampler plugin.
#include "mixture_sampler.hpp"
#include "mppi/abi.hpp"

MPPI_EXPORT_PLUGIN(mppi::plugins::MixtureSampler, kSampler, mixture, "1.0.0",
                   "Gaussian noise with shares of the rollouts around offset or absolute control sequences "
                   "(e.g. braking, hover), from Philox4x32-10");

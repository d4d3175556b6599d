// Export of the `gaussian` sampler plugin.
#include "gaussian_sampler.hpp"
#include "mppi/abi.hpp"

MPPI_EXPORT_PLUGIN(mppi::plugins::GaussianSampler, kSampler, gaussian, "1.0.0",
                   "Gaussian exploration noise (diagonal sigma or full covariance, optional mean) from Philox4x32-10");

// Export of the `model_sim` transport plugin.
#include "model_sim.hpp"
#include "mppi/abi.hpp"

MPPI_EXPORT_PLUGIN(mppi::plugins::ModelSim, kTransport, model_sim, "1.0.0",
                   "lock-step simulator that integrates the pipeline's dynamics plugin");

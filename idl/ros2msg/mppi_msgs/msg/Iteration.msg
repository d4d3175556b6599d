# One control iteration of the mppi executive: the row of timing.csv and the
# optimizer's internals. Stamped with the transport's clock.
std_msgs/Header header
uint64 iteration
float64 elapsed        # [s] since the start of the run
bool optimized         # false: the failsafe (or a failed cycle) sent the command
int32 failsafe         # 1 while the failsafe is engaged
float64 sample_ms      # [ms] stage times of the optimizer
float64 rollout_ms
float64 cost_ms
float64 update_ms
float64 smooth_ms
float64 iteration_ms   # [ms] the whole optimizer iteration
float64 cycle_ms       # [ms] the whole control cycle
float64 ess            # effective sample size, 1 / sum w_k^2
float64 lambda         # temperature
float64 min_cost
float64 mean_cost
int32 rejected         # rollouts with a non-finite cost
int32 goal_index
float64 speed          # [m/s] norm of the body-frame linear velocity

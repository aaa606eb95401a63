# Ground truth of the plant at one step, for evaluation only (not for control).

# Values of command_source.
uint8 COMMAND_FRESH = 0      # the command answering this step was applied
uint8 COMMAND_STALE = 1      # an older command was held (real-time mode, within the time-out)
uint8 COMMAND_FALLBACK = 2   # no usable command: passive, u1 = u2 = 0
uint8 COMMAND_REFUSED = 3    # a command came from a publisher that is not the configured controller

std_msgs/Header header       # stamp: simulation time t_k of the sample
uint64 step                  # [1] plant step index k

suspension_msgs/HalfCarState state  # noise-free state at t_k

float64 heave_accel          # [m/s^2] body heave acceleration, d(x2)/dt
float64 pitch_accel          # [rad/s^2] body pitch acceleration, d(x4)/dt
float64 front_deflection     # [m] front suspension deflection Delta y_f, eq. (7)
float64 rear_deflection      # [m] rear suspension deflection Delta y_r, eq. (7)
float64 front_deflection_rate  # [m/s] time derivative of Delta y_f
float64 rear_deflection_rate   # [m/s] time derivative of Delta y_r
float64 front_tyre_load      # [N] dynamic tyre load Z_f = F_tf + F_bf, eq. (5)
float64 rear_tyre_load       # [N] dynamic tyre load Z_r = F_tr + F_br, eq. (5)
float64 front_static_load    # [N] static tyre load F_f, eq. (6)
float64 rear_static_load     # [N] static tyre load F_r, eq. (6)
float64 body_mass            # [kg] body mass M of the plant at t_k (changes with a plant event)
float64 body_inertia         # [kg m^2] body pitch inertia I of the plant at t_k
float64 front_road_elevation # [m] y_o1 used by the plant at t_k
float64 rear_road_elevation  # [m] y_o2 used by the plant at t_k
float64 u1_applied           # [N] front actuator force applied over [t_k, t_k+1)
float64 u2_applied           # [N] rear actuator force applied over [t_k, t_k+1)
bool command_fresh           # true when u1/u2 applied come from the command answering t_k
uint8 command_source         # one of COMMAND_* above
bool actuator_limited        # true when the plant's actuator force/slew limits changed the command
bool road_held               # true when road sample k+1 was missing and the last one was held
bool command_saturated       # true when the fresh command applied was clipped to the controller's force limit (its saturated flag)
bool command_measurement_rejected  # true when the fresh command applied answered a rejected measurement (its flag)

# Ground truth of the plant for `count` consecutive steps, for evaluation only (not for control).
# One array per PlantTruth field (struct of arrays): sample i is plant step first_step + i at
# simulation time (first_step + i) * period_ns. One message per block costs the plant, the monitor
# and the recorder far less than one PlantTruth per step (docs/realtime.md); the values are the same
# as PlantTruth's, and the bag tools expand a block into per-step rows.

std_msgs/Header header       # stamp: simulation time of the first sample
uint64 first_step            # [1] plant step index k of the first sample
uint64 period_ns             # [ns] time between two samples (the plant's step dt)
uint32 count                 # [1] samples in this block: the length of every array below

# The noise-free state at t_k (PlantTruth.state).
float64[] y_c                # [m] x1, body heave
float64[] y_c_dot            # [m/s] x2, body heave rate
float64[] phi                # [rad] x3, body pitch
float64[] phi_dot            # [rad/s] x4, body pitch rate
float64[] y_1                # [m] x5, front unsprung-mass displacement
float64[] y_1_dot            # [m/s] x6, front unsprung-mass velocity
float64[] y_2                # [m] x7, rear unsprung-mass displacement
float64[] y_2_dot            # [m/s] x8, rear unsprung-mass velocity
float64[] u1_applied_last    # [N] front actuator force applied over [t_k-1, t_k)
float64[] u2_applied_last    # [N] rear actuator force applied over [t_k-1, t_k)

float64[] heave_accel        # [m/s^2] body heave acceleration, d(x2)/dt
float64[] pitch_accel        # [rad/s^2] body pitch acceleration, d(x4)/dt
float64[] front_deflection   # [m] front suspension deflection Delta y_f, eq. (7)
float64[] rear_deflection    # [m] rear suspension deflection Delta y_r, eq. (7)
float64[] front_deflection_rate  # [m/s] time derivative of Delta y_f
float64[] rear_deflection_rate   # [m/s] time derivative of Delta y_r
float64[] front_tyre_load    # [N] dynamic tyre load Z_f = F_tf + F_bf, eq. (5)
float64[] rear_tyre_load     # [N] dynamic tyre load Z_r = F_tr + F_br, eq. (5)
float64[] front_static_load  # [N] static tyre load F_f, eq. (6)
float64[] rear_static_load   # [N] static tyre load F_r, eq. (6)
float64[] body_mass          # [kg] body mass M of the plant at t_k
float64[] body_inertia       # [kg m^2] body pitch inertia I of the plant at t_k
float64[] front_road_elevation  # [m] y_o1 used by the plant at t_k
float64[] rear_road_elevation   # [m] y_o2 used by the plant at t_k
float64[] u1_applied         # [N] front actuator force applied over [t_k, t_k+1)
float64[] u2_applied         # [N] rear actuator force applied over [t_k, t_k+1)
# The suspension's component forces at t_k, each positive when it pulls body and wheel together (it acts
# on the body as -F): spring (curve or k1 dy + kn dy^3), damper (curve or b_e / b_c), bump stop (0
# within its clearance). Their sum is the suspension force; the tyre's is front/rear_tyre_load.
float64[] front_spring_force     # [N]
float64[] rear_spring_force      # [N]
float64[] front_damper_force     # [N]
float64[] rear_damper_force      # [N]
float64[] front_bump_stop_force  # [N]
float64[] rear_bump_stop_force   # [N]
# The command flags below describe the command that answered t_k; with an actuator delay of d steps it
# acts over [t_k+d, t_k+d+1), and u1/u2_applied above come from the command of step k - d.
uint8[] command_source       # one of PlantTruth.COMMAND_* (0 fresh, 1 stale, 2 fallback, 3 refused)
bool[] command_fresh         # true when u1/u2 applied come from the command answering t_k
bool[] actuator_limited      # true when the plant's actuator force/slew limits changed the force applied
bool[] road_held             # true when road sample k+1 was missing and the last one was held
bool[] command_saturated     # true when the fresh command applied was clipped to the controller's force limit
bool[] command_measurement_rejected  # true when the fresh command applied answered a rejected measurement
bool[] front_tyre_contact    # true when the total front tyre force F_static - Z_f is > 0 (false: airborne,
                             # or with the paper's linear tyre a tyre pulling the wheel down)
bool[] rear_tyre_contact     # true when F_static - Z_r > 0

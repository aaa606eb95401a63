# The eight states of the half car, eq. (3)-(4), as the controller measures them
# (x1 ... x8 of the paper). Positive heave is upwards, positive pitch lifts the front.

std_msgs/Header header       # stamp: simulation time t_k of the sample
uint64 step                  # [1] plant step index k (t_k = k * dt)

float64 y_c                  # [m] x1, body heave at the centre of mass
float64 y_c_dot              # [m/s] x2, body heave rate
float64 phi                  # [rad] x3, body pitch angle
float64 phi_dot              # [rad/s] x4, body pitch rate
float64 y_1                  # [m] x5, front unsprung-mass displacement
float64 y_1_dot              # [m/s] x6, front unsprung-mass velocity
float64 y_2                  # [m] x7, rear unsprung-mass displacement
float64 y_2_dot              # [m/s] x8, rear unsprung-mass velocity

float64 u1_applied_last      # [N] front actuator force applied over [t_k-1, t_k), as its force sensor reads it
float64 u2_applied_last      # [N] rear actuator force applied over [t_k-1, t_k)

bool accel_valid             # true when the plant carries body accelerometers and the two fields below hold their readings
float64 heave_accel          # [m/s^2] measured body heave acceleration at t_k (force held until t_k); 0 without accelerometers
float64 pitch_accel          # [rad/s^2] measured body pitch acceleration at t_k; 0 without accelerometers

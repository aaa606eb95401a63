# Actuator forces answering one measured state.

std_msgs/Header header       # stamp: the stamp of the HalfCarState this command answers
uint64 step                  # [1] step index of the HalfCarState this command answers

float64 u1                   # [N] front actuator force, eq. (2)
float64 u2                   # [N] rear actuator force, eq. (2)
float64 u_y                  # [N] lumped heave force u_y = u1 + u2, eq. (11)
float64 u_phi                # [N m] lumped pitch moment u_phi = a*u1 - b*u2, eq. (25)
float64 s1                   # [m/s] heave sliding variable s1 = Lambda*x1 + x2, eq. (9)
float64 s2                   # [rad/s] pitch sliding variable s2 = Lambda*x3 + x4, eq. (25)
bool saturated               # true when u1 or u2 was clipped to the actuator force limit
bool measurement_rejected    # true when the state was non-finite or absurd: command held, no adaptation

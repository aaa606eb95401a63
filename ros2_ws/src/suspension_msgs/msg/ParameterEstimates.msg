# Online estimates of the adaptive laws, eq. (15)/(25) or a comparison law.

std_msgs/Header header       # stamp: the stamp of the state the estimates were updated with
string law                   # adaptive law: proposed, proposed_normalized, gradient, sigma_modification, e_modification, passive
string regressor             # regressor: paper, piecewise, or nn with its basis ("nn d4x0.1^1 r8x2^3": hats a side x range ^ grading)

float64 theta1_hat           # [1/kg] estimate of theta1 = 1/M
float64 theta2_hat           # [1/(kg m^2)] estimate of theta2 = 1/I
float64 mass_hat             # [kg] M_hat = 1/theta1_hat
float64 inertia_hat          # [kg m^2] I_hat = 1/theta2_hat
float64[] w1_hat             # [m/s^2 per regressor unit] heave NN weights w1_hat (theta1 excluded)
float64[] w2_hat             # [rad/s^2 per regressor unit] pitch NN weights w2_hat (theta2 excluded)
float64 p1_min_eigenvalue    # [regressor unit^2 s] smallest eigenvalue of P1, eq. (13): excitation of the heave channel
float64 p2_min_eigenvalue    # [regressor unit^2 s] smallest eigenvalue of P2: excitation of the pitch channel
float64 heave_excitation     # [(m/s^2)^2 s] theta1_hat^2 times what P1 knows of theta1 (Schur complement); below the minimum: not excited
float64 pitch_excitation     # [(rad/s^2)^2 s] the same for the pitch channel
bool heave_excited           # true when the heave excitation is above its minimum; false: estimates held, not converged
bool pitch_excited           # true when the pitch excitation is above its minimum (else held, not converged)

# Suspension performance checks of eq. (5) and (8), running since the start of the run.

std_msgs/Header header             # stamp: simulation time of the latest ground-truth sample

float64 front_tyre_load_ratio      # [1] |Z_f| / F_f now; road holding needs < 1, eq. (5)
float64 rear_tyre_load_ratio       # [1] |Z_r| / F_r now
float64 front_deflection_ratio     # [1] |Delta y_f| / Delta y_f_max now; needs <= 1, eq. (8)
float64 rear_deflection_ratio      # [1] |Delta y_r| / Delta y_r_max now

float64 heave_rms                  # [m] running RMS of body heave y_c
float64 pitch_rms                  # [rad] running RMS of body pitch phi
float64 heave_accel_rms            # [m/s^2] running RMS of body heave acceleration
float64 pitch_accel_rms            # [rad/s^2] running RMS of body pitch acceleration

float64 peak_front_tyre_load_ratio # [1] largest |Z_f| / F_f so far
float64 peak_rear_tyre_load_ratio  # [1] largest |Z_r| / F_r so far
float64 peak_front_deflection      # [m] largest |Delta y_f| so far
float64 peak_rear_deflection       # [m] largest |Delta y_r| so far
float64 deflection_limit           # [m] Delta y_max used for the ratios

uint32 front_tyre_load_violations  # [1] samples with |Z_f| >= F_f
uint32 rear_tyre_load_violations   # [1] samples with |Z_r| >= F_r
uint32 front_deflection_violations # [1] samples with |Delta y_f| > Delta y_max
uint32 rear_deflection_violations  # [1] samples with |Delta y_r| > Delta y_max
uint32 front_airborne_steps        # [1] samples with the front tyre off the road (PlantTruthBlock.front_tyre_contact false)
uint32 rear_airborne_steps         # [1] samples with the rear tyre off the road
uint32 fallback_steps              # [1] plant steps run passive because no usable command arrived
uint32 saturated_steps             # [1] commands whose force was clipped by saturation
uint32 samples                     # [1] ground-truth samples checked so far

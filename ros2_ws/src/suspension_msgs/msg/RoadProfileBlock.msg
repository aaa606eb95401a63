# Road elevation under the front and rear tyres (y_o1, y_o2 of Table 1) for `count` consecutive
# samples of the plant's time grid: sample i is at simulation time (first_step + i) * period_ns.
# One array per RoadProfile field (struct of arrays); the rear tyre meets the same road
# (a + b) / V later than the front tyre.

std_msgs/Header header       # stamp: simulation time of the first sample; frame_id unused
uint64 first_step            # [1] time-grid index of the first sample
uint64 period_ns             # [ns] time between two samples (the plant's step dt)
uint32 count                 # [1] samples in this block: the length of every array below
float64 speed                # [m/s] vehicle forward speed V

float64[] distance           # [m] distance travelled by the front tyre contact point
float64[] front_elevation    # [m] road elevation under the front tyre, y_o1
float64[] front_velocity     # [m/s] time derivative of y_o1
float64[] rear_elevation     # [m] road elevation under the rear tyre, y_o2
float64[] rear_velocity      # [m/s] time derivative of y_o2

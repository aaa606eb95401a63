# Road elevation under the front and rear tyres (y_o1, y_o2 of Table 1).
# The rear tyre meets the same road (a + b) / V later than the front tyre.

std_msgs/Header header       # stamp: simulation time of the sample; frame_id unused

float64 distance             # [m] distance travelled by the front tyre contact point
float64 speed                # [m/s] vehicle forward speed V
float64 front_elevation      # [m] road elevation under the front tyre, y_o1
float64 front_velocity       # [m/s] time derivative of y_o1
float64 rear_elevation       # [m] road elevation under the rear tyre, y_o2
float64 rear_velocity        # [m/s] time derivative of y_o2

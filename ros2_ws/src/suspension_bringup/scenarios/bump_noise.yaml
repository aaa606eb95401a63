# Fig. 10: the bump with a high-frequency sinusoid on the measured body velocity x2. The
# paper gives neither amplitude nor frequency; 0.01 m/s at 50 Hz is chosen here.
name: bump_noise
description: bump road with a 0.01 m/s, 50 Hz sinusoid on the measured heave velocity (Fig. 10)
duration: 10.0
road:
  type: bump
  speed: 11.1111111111
noise:
  sine_amplitude: 0.01
  sine_frequency: 50.0
controller:
  law: proposed
  regressor: piecewise

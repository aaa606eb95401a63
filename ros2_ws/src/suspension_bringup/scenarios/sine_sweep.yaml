# The paper's "bounce sine sweep" road: CarSim's profile is not published; this one sweeps
# 1 cm of amplitude from 0.5 Hz to 5 Hz (at 40 km/h) over 100 m.
name: sine_sweep
description: bounce sine sweep 0.5-5 Hz, 1 cm amplitude, 40 km/h
duration: 10.0
road:
  type: sine_sweep
  speed: 11.1111111111
  sweep_amplitude: 0.01
  sweep_f_start: 0.5
  sweep_f_end: 5.0
  sweep_start: 2.0
  sweep_span: 100.0
controller:
  law: proposed_normalized
  regressor: piecewise

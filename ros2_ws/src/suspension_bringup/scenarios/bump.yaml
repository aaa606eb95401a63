# The paper's bump road (Table 2): a 3.5 cm high, 40 cm long (1 - cos) bump at 40 km/h.
name: bump
description: Table 2 half car over the 3.5 cm x 40 cm bump at 40 km/h, paper x(0) and theta_hat(0)
duration: 10.0
rate: 1000.0
mode: lockstep
initial_state: [0.01, 0.0, 0.01, 0.0, 0.01, 0.0, 0.01, 0.0]
road:
  type: bump
  speed: 11.1111111111   # [m/s] 40 km/h
  bump_height: 0.035     # [m]
  bump_length: 0.40      # [m]
  bump_position: 5.0     # [m] the front tyre meets the bump at t = 0.45 s
controller:
  law: proposed_normalized
  regressor: piecewise

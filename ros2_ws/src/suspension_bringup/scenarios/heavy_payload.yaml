# A heavier payload: 300 kg more body mass and 25 % more pitch inertia than Table 2; the
# controller starts from the same theta_hat(0) and must find the new values.
name: heavy_payload
description: bump road with M = 1890 kg, I = 937.5 kg m^2
duration: 10.0
plant:
  M: 1890.0
  I: 937.5
road:
  type: bump
controller:
  law: proposed_normalized
  regressor: piecewise

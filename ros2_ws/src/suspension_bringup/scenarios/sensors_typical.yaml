# Typical suspension sensors on the sensors_clean road: white noise of 0.1 mm, 1 mm/s on the body
# heave and the wheels, 0.1 mrad, 1 mrad/s on pitch; force sensors 10 N; body accelerometers
# 0.02 m/s^2 and 0.02 rad/s^2 (the default estimator regresses on them; the paper's laws do not).
name: sensors_typical
description: ISO 8608 class C road at 60 km/h, 20 s, typical sensor noise
duration: 20.0
road:
  type: iso8608
  iso_class: C
  speed: 16.6666666667
  seed: 7
noise:
  sigma: [1.0e-4, 1.0e-3, 1.0e-4, 1.0e-3, 1.0e-4, 1.0e-3, 1.0e-4, 1.0e-3]
  force_sigma: 10.0
  accelerometers: true
  accel_sigma: [0.02, 0.02]
  seed: 1
controller:
  law: proposed_normalized    # the default configuration: with accelerometers the estimator is accel_iv
  regressor: piecewise        # (the body accelerometer regression, estimator: auto; docs/estimation.md)
  # what the sensors' data sheet says (white noise and quantisation, SI): the default estimator
  # compensates the feature noise it implies
  sensor_sigma: [0.0001, 0.001, 0.0001, 0.001, 0.0001, 0.001, 0.0001, 0.001]

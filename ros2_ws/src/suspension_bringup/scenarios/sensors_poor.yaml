# Poor sensors: three times the noise of sensors_typical on the same road, and 0.1 mm / 1 mm/s
# quantisation of the positions and velocities.
name: sensors_poor
description: ISO 8608 class C road at 60 km/h, 20 s, 3x typical sensor noise, quantised
duration: 20.0
road:
  type: iso8608
  iso_class: C
  speed: 16.6666666667
  seed: 7
noise:
  sigma: [3.0e-4, 3.0e-3, 3.0e-4, 3.0e-3, 3.0e-4, 3.0e-3, 3.0e-4, 3.0e-3]
  quantum: [1.0e-4, 1.0e-3, 1.0e-4, 1.0e-3, 1.0e-4, 1.0e-3, 1.0e-4, 1.0e-3]
  force_sigma: 30.0
  accelerometers: true
  accel_sigma: [0.06, 0.06]
  seed: 1
controller:
  law: proposed_normalized    # the default configuration: with accelerometers the estimator is accel_iv
  regressor: piecewise        # (the body accelerometer regression, estimator: auto; docs/estimation.md)
  # what the sensors' data sheet says (white noise and quantisation, SI): the default estimator
  # compensates the feature noise it implies
  sensor_sigma: [0.0003014, 0.003014, 0.0003014, 0.003014, 0.0003014, 0.003014, 0.0003014, 0.003014]

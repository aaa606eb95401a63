# The reference road of the sensor study with ideal sensors: ISO 8608 class C at 60 km/h, 20 s.
# sensors_typical and sensors_poor drive the same road with real sensors.
name: sensors_clean
description: ISO 8608 class C road at 60 km/h, 20 s, ideal sensors (noise-free reference)
duration: 20.0
road:
  type: iso8608
  iso_class: C
  speed: 16.6666666667
  seed: 7
controller:
  law: proposed_normalized
  regressor: piecewise

# Every controller with ideal and with typical sensors (the shipped sensors_typical set: state noise, force
# sensors, body accelerometers, the sensors' sigma told to the controller), ISO C at 72 km/h, three seeds,
# 10 s from equilibrium on the paper's plant (66 runs; scripts/sweep.sh sweeps/sensors.yaml). The README's
# typical-sensors column of the scorecard is this sweep's summary.md.
name: sensors
duration: 10.0
laws: [passive, skyhook, hybrid, lqr, lqr_adaptive, proposed_normalized, proposed, gradient, sigma_modification,
       e_modification, proposed_iv]
road_classes: [C]
speeds_kmh: [72]
payloads: [nominal]
sensors: [clean, typical]
seeds: [0, 1, 2]
regressor: piecewise
plants: [paper]

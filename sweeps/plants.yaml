# Every controller on the paper's plant and on the realistic sedan (realistic_sedan.yaml: one-sided tyres,
# measured-style spring and damper curves, bump stops, 20 Hz actuators with 2 ms delay) on the same ISO 8608
# roads A, C and E at 72 km/h, three seeds, 10 s from equilibrium (198 runs; scripts/sweep.sh sweeps/plants.yaml).
# The README's "A plant made of real components" table is scripts/tools/plant_report.py over this sweep.
name: plants
duration: 10.0
laws: [passive, skyhook, hybrid, lqr, lqr_adaptive, proposed_normalized, proposed, gradient, sigma_modification,
       e_modification, proposed_iv]
road_classes: [A, C, E]
speeds_kmh: [72]
plants: [paper, realistic]
seeds: [0, 1, 2]
regressor: piecewise

# The project's scorecard: every controller on ISO 8608 roads A-E at three speeds, nominal and
# heavy payload, three seeds, 10 s each from equilibrium, on the paper's plant and the realistic sedan
# (1980 runs; scripts/sweep.sh sweeps/scorecard.yaml).
# The README's "Baselines and the scorecard" table is this sweep's summary.md.
name: scorecard
duration: 10.0
laws: [passive, skyhook, hybrid, lqr, lqr_adaptive, proposed_normalized, proposed, gradient, sigma_modification,
       e_modification, proposed_iv]
road_classes: [A, B, C, D, E]
speeds_kmh: [36, 72, 108]
payloads: [nominal, heavy]
sensors: [clean]
seeds: [0, 1, 2]
regressor: piecewise
plants: [paper, realistic]   # the realistic sedan beside the paper's plant (sweeps/plants.yaml is the small version)

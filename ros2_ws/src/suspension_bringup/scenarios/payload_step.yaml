# A payload step: 300 kg more body mass and 25 % more pitch inertia at t = 10 s, on an ISO 8608
# class C road at 60 km/h. The estimates must follow (scripts/tools/estimation_study.py).
name: payload_step
description: +300 kg and +25 % inertia at t = 10 s, ISO 8608 class C road at 60 km/h, 20 s
duration: 20.0
road:
  type: iso8608
  iso_class: C
  speed: 16.6666666667
  seed: 7
plant_events:
  - {t: 10.0, M: 1890.0, I: 937.5}
controller:
  law: proposed_normalized
  regressor: piecewise

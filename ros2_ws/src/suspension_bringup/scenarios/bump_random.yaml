# The paper's third road: the bump, then straight road with random roughness (ISO 8608 class B).
name: bump_random
description: bump followed by an ISO 8608 class B random road, 40 km/h
duration: 10.0
road:
  type: bump_random
  speed: 11.1111111111
  bump_position: 5.0
  iso_class: B
  seed: 1
controller:
  law: proposed_normalized
  regressor: piecewise

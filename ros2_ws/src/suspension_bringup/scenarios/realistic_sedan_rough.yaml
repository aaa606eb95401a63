# The realistic_sedan plant (see that file for where each number comes from) on a rough road: ISO 8608
# class D at 80 km/h for 20 s, where the paper's plant lifts wheels and runs past its travel limit.
name: realistic_sedan_rough
description: mid-size sedan with real components on an ISO 8608 class D road at 80 km/h, 20 s
duration: 20.0
rate: 1000.0
mode: lockstep
initial_state: [0.01, 0.0, 0.01, 0.0, 0.01, 0.0, 0.01, 0.0]
road:
  type: iso8608
  iso_class: D
  speed: 22.2222222222   # [m/s] 80 km/h
  seed: 3
plant:
  M: 1390.0
  I: 2400.0
  a: 1.18
  b: 1.62
  m_f: 85.0
  m_r: 75.0
  k_f2: 440000.0
  k_r2: 440000.0
  b_f2: 300.0
  b_r2: 300.0
  tyre_contact: one_sided
  spring_curve:
    deflection: [-0.09, -0.06, -0.03, 0.0, 0.03, 0.06, 0.09]
    front: [-7100.0, -4100.0, -1850.0, 0.0, 1830.0, 3660.0, 5490.0]
    rear: [-6000.0, -3400.0, -1520.0, 0.0, 1500.0, 3000.0, 4500.0]
  damper_curve:
    velocity: [-1.0, -0.52, -0.26, -0.1, -0.05, 0.0, 0.05, 0.1, 0.26, 0.52, 1.0]
    front: [-1600.0, -1200.0, -900.0, -540.0, -300.0, 0.0, 500.0, 900.0, 1700.0, 2500.0, 3400.0]
    rear: [-1360.0, -1020.0, -765.0, -459.0, -255.0, 0.0, 425.0, 765.0, 1445.0, 2125.0, 2890.0]
  bump_stop: {clearance: 0.07, stiffness: 3.2e7, exponent: 2.0}
  k_f1: 61000.0
  k_r1: 50000.0
  k_nf1: 0.0
  k_nr1: 0.0
  b_e: 6500.0
  b_c: 3500.0
actuator: {force_limit: 12000.0, slew_limit: 500000.0, bandwidth_hz: 20.0, delay_steps: 2}
controller:
  law: proposed_normalized
  regressor: piecewise

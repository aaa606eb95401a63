# The realistic sedan of realistic_sedan.yaml (one-sided tyres, digressive dampers, progressive springs,
# bump stops, 20 Hz actuators) on a rough road, with a controller that is told none of those forms: the nn
# regressor learns the spring and damper curves online while it estimates M and I (docs/estimation.md,
# "Learning the forces"). The loop is LQR on the estimates (lqr_adaptive): the paper's sliding-mode law
# falls into a wheel-hop limit cycle with these actuators (docs/plant-components.md), whatever regressor.
# The plant's numbers are realistic_sedan.yaml's; see the comments there.
name: realistic_sedan_nn
description: realistic sedan, ISO 8608 C at 70 km/h, LQR on the estimates of the nn regressor (learned spring and damper curves)
duration: 20.0
rate: 1000.0
mode: lockstep
initial_state: [0.01, 0.0, 0.01, 0.0, 0.01, 0.0, 0.01, 0.0]
road:
  type: iso8608
  iso_class: C
  speed: 19.4444444444   # [m/s] 70 km/h
  seed: 7
plant:
  # Curb mass 1550 kg with two occupants' worth less fuel; unsprung 160 kg -> sprung 1390 kg.
  M: 1390.0
  # Pitch radius of gyration about 1.3 m (about 0.46 of the wheelbase): 1390 * 1.3^2 = 2350.
  I: 2400.0
  # Wheelbase 2.80 m, 58 % of the sprung mass on the front axle: a = 0.42 * 2.80, b = 0.58 * 2.80.
  a: 1.18
  b: 1.62
  # Unsprung mass per axle: wheel, tyre, brake, hub and knuckle, half the links and strut (about
  # 42 kg a front corner, 37 kg a rear one).
  m_f: 85.0
  m_r: 75.0
  # Tyres 225/45 R17 at 2.4 bar: vertical rate about 220 kN/m each, 440 kN/m an axle; rolling-tyre
  # damping is small, about 150 N s/m a tyre.
  k_f2: 440000.0
  k_r2: 440000.0
  b_f2: 300.0
  b_r2: 300.0
  tyre_contact: one_sided
  # Ride frequencies 1.30 Hz front, 1.40 Hz rear (rear stiffer, against pitch on bumps): ride rate
  # (2 pi f)^2 * sprung mass on the axle = 53.8 / 45.2 kN/m; less the tyre in series, wheel rates
  # 61 / 50 kN/m. Linear within +-30 mm, progressive towards the bump stop in compression (the
  # spring's closing coils and the helper spring), linear in rebound.
  spring_curve:
    deflection: [-0.09, -0.06, -0.03, 0.0, 0.03, 0.06, 0.09]
    front: [-7100.0, -4100.0, -1850.0, 0.0, 1830.0, 3660.0, 5490.0]
    rear: [-6000.0, -3400.0, -1520.0, 0.0, 1500.0, 3000.0, 4500.0]
  # Digressive twin-tube dampers at the standard dynamometer points 0.05 / 0.1 / 0.26 / 0.52 / 1.0 m/s:
  # rebound 250 / 450 / 850 / 1250 / 1700 N, compression 150 / 270 / 450 / 600 / 800 N a front corner
  # (steep bleed below 0.1 m/s, blow-off above), doubled for the axle; the rear 85 % of the front.
  # Low-speed damping ratio about 0.6, 0.35-0.4 at 0.26 m/s.
  damper_curve:
    velocity: [-1.0, -0.52, -0.26, -0.1, -0.05, 0.0, 0.05, 0.1, 0.26, 0.52, 1.0]
    front: [-1600.0, -1200.0, -900.0, -540.0, -300.0, 0.0, 500.0, 900.0, 1700.0, 2500.0, 3400.0]
    rear: [-1360.0, -1020.0, -765.0, -459.0, -255.0, 0.0, 425.0, 765.0, 1445.0, 2125.0, 2890.0]
  # Polyurethane jounce bumpers (and the rebound stop in the damper) engage 70 mm from static and
  # reach about 10 kN a corner 25 mm later: 2 * 10000 / 0.025^2 = 3.2e7 N/m^2 an axle, quadratic.
  bump_stop: {clearance: 0.07, stiffness: 3.2e7, exponent: 2.0}
  # The paper's forms, as linear equivalents of the curves above (they no longer act in this plant:
  # the curves replace them; the linearised model and the tools that print it use these).
  k_f1: 61000.0
  k_r1: 50000.0
  k_nf1: 0.0
  k_nr1: 0.0
  b_e: 6500.0
  b_c: 3500.0
# An electro-hydraulic actuator per corner: about 20 Hz bandwidth, 2 ms from command to valve (bus,
# driver), 6 kN a corner, and a force rate of 500 kN/s an axle.
actuator: {force_limit: 12000.0, slew_limit: 500000.0, bandwidth_hz: 20.0, delay_steps: 2}
controller:
  law: lqr_adaptive
  regressor: nn
  # The basis (the defaults, as measured: docs/estimation.md): per axle 4 hat functions a side over
  # +-0.1 m of deflection and 8 a side over +-2 m/s of rate, the rate's knots graded towards zero.
  nn: {deflection_range: 0.1, deflection_size: 4, rate_range: 2.0, rate_size: 8, rate_grading: 3.0}
  # 49 entries a channel (48 weights and theta) need a longer memory than piecewise's 9: forgetting
  # 0.1 /s (about 10 s) instead of 1.2 /s (Gamma: nn's own default).
  heave: {l: 0.1}
  pitch: {l: 0.1}

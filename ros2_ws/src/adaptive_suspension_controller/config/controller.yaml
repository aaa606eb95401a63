# Parameters of the adaptive_suspension_controller node, tuned for the paper's scenarios
# (Table 2 vehicle, the paper's x(0) and theta_hat(0), bump / bounce sine sweep / bump +
# random roads at 40 km/h, 1 kHz):
#   ros2 run adaptive_suspension_controller controller --ros-args --params-file controller.yaml
# The printed list of tuning values is garbled (docs/paper-notes.md); only k1 = k2 = 150 is the paper's.
adaptive_suspension_controller:
  ros__parameters:
    law: proposed_normalized    # proposed | proposed_normalized | gradient | sigma_modification | e_modification | passive | proposed_iv
    regressor: piecewise        # piecewise (configured a, b, ext/comp dampers) | paper (as printed) | nn (learns the curves)
    # The nn regressor's basis (used with regressor: nn; then delete the Gamma lists below: the node sizes
    # its own, 49 entries with these): per axle hats over +-deflection_range and +-rate_range.
    nn.deflection_range: 0.1    # [m]
    nn.deflection_size: 4       # hat functions a side, per axle
    nn.deflection_grading: 1.0  # knot i at range*(i/size)^grading
    nn.rate_range: 2.0          # [m/s]
    nn.rate_size: 8
    nn.rate_grading: 3.0        # finer near zero: the dampers' bleed
    rate: 1000.0                # [Hz] = plant rate; dt = 1/rate
    a: 1.18                     # [m] Table 2
    b: 1.77                     # [m] Table 2
    theta1_0: 0.000833333333333 # [1/kg] theta1_hat(0) = 1/1200 (paper)
    theta2_0: 0.002             # [1/(kg m^2)] theta2_hat(0) = 1/500 (paper)
    mass_min: 500.0             # [kg] projection of M_hat: never divide by a vanishing theta1_hat
    mass_max: 5000.0            # [kg]
    inertia_min: 100.0          # [kg m^2]
    inertia_max: 5000.0         # [kg m^2]
    force_limit: 10000.0        # [N] |u1|, |u2| saturation (the paper gives none)
    estimates_every: 10         # publish ParameterEstimates every 10 states (100 Hz)
    measurement_delay: 0        # [steps] known delay of the measured state (the regression pairs forces with it)
    probe_amplitude: [0.0, 0.0] # [N, N m] known multisine added to u_y, u_phi (proposed_iv needs one: 1500, 1500)
    probe_seed: 0               # seed of the probe's phases
    estimator: auto             # who estimates: law (the law's own, as printed) | accel_iv (body accelerometers) | auto
    estimator_memory: [0.1, 1.2]  # [1/s] accel_iv's forgetting: slow (10 s) unless a body change is seen, then fast
    sensor_sigma: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]  # [SI] accel_iv: state sensor noise (0: none told)
    probe_max: [1000.0, 1000.0] # [N, N m] accel_iv: the scheduled probe's largest amplitude
    change_ratio: 2.0           # accel_iv: a change is seen when the residual's 0.2 s mean square exceeds 2x its level
    control_filter: 0.0         # [s] low-pass on the states the control law uses (proposed_iv settings: 0.0016)
    excitation_every: 50        # measure the excitation of each channel every 50 states (0: no gate)
    excitation_min: [1.0e-8, 1.0e-8]  # [(m/s^2)^2 s, (rad/s^2)^2 s] below: "not excited", estimates held
    heave.Lambda: 10.0          # [1/s] s1 = Lambda*x1 + x2, eq. (9)
    heave.k1: 150.0             # [1/s] the paper's k1
    heave.filter_k: 0.005       # [s] filter constant k of eq. (12): 5 control periods
    heave.l: 1.2                # [1/s] forgetting of P1, Q1 (eq. 13): 0.8 s of memory (payload to 2 % in 2.2 s; 1.5: sine_sweep I 0.9 % off)
    heave.quadrature: cubic     # step means of the regression: cubic (4 samples) | trapezoid (biased on rough roads)
    heave.sigma: 100.0          # leakage gain sigma of eq. (15)
    # Gamma1 diagonal ~ 1/P1_ii on the bump road at t = 1 s (cubic entries floored); theta1 last.
    # These two Gamma lists are for the piecewise regressor (9 entries); with regressor: paper
    # delete them and the node takes the paper regressor's tuned 7-entry defaults.
    heave.Gamma: [50.0, 50.0, 140.0, 140.0, 30000.0, 1000000.0, 50000.0, 1000000.0, 0.000002]
    heave.delta: 1.0e-09        # (P + delta I)^-1 regularisation of proposed_normalized
    pitch.Lambda: 10.0          # [1/s]
    pitch.k1: 150.0             # [1/s] the paper's k2
    pitch.filter_k: 0.005       # [s]
    pitch.l: 1.2                # [1/s]
    pitch.quadrature: cubic
    pitch.sigma: 100.0
    pitch.Gamma: [33.0, 33.0, 50.0, 50.0, 20000.0, 1000000.0, 17000.0, 1000000.0, 0.0000043]
    pitch.delta: 1.0e-09

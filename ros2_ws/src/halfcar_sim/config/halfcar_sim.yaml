# Parameters of the halfcar_sim node (ROS 2 parameter file):
#   halfcar_sim --ros-args --params-file config/halfcar_sim.yaml
# Plant values are Table 2 of the paper; the initial state is the paper's x(0).
halfcar_sim:
  ros__parameters:
    mode: lockstep              # lockstep (deterministic) or realtime (wall clock)
    rate: 1000.0                # [Hz] plant step rate
    duration: 10.0              # [s] simulated time; 0 runs forever
    command_timeout: 0.5        # [s] wall time to wait for a command before a passive step
    wait_for_command: true      # false: open-loop passive run without a controller
    initial_state: [0.01, 0.0, 0.01, 0.0, 0.01, 0.0, 0.01, 0.0]  # x1..x8 [m, m/s, rad, rad/s, m, m/s, m, m/s]
    noise_sigma: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]         # Gaussian noise per state (state units)
    noise_sine_amplitude: 0.0   # [m/s] Fig. 10 sinusoid on the measured y_c_dot
    noise_sine_frequency: 50.0  # [Hz]
    noise_seed: 0
    plant.M: 1590.0             # [kg]
    plant.I: 750.0              # [kg m^2]
    plant.m_f: 120.0            # [kg]
    plant.m_r: 150.0            # [kg]
    plant.k_f1: 15000.0         # [N/m]
    plant.k_r1: 15000.0         # [N/m]
    plant.k_nf1: 1000.0         # [N/m^3]
    plant.k_nr1: 1000.0         # [N/m^3]
    plant.k_f2: 200000.0        # [N/m]
    plant.k_r2: 140000.0        # [N/m]
    plant.b_f2: 1500.0          # [N s/m]
    plant.b_r2: 2000.0          # [N s/m]
    plant.b_e: 1500.0           # [N s/m] extension
    plant.b_c: 1200.0           # [N s/m] compression
    plant.a: 1.18               # [m]
    plant.b: 1.77               # [m]
    plant.g: 9.81               # [m/s^2]
    # The plant's real components (halfcar_sim/components.py): '' keeps the paper's spring, damper
    # and no bump stop; a curve or the stop is a YAML mapping, e.g.
    # plant.damper_curve: "{velocity: [-1.0, 0.0, 1.0], front: [-1500.0, 0.0, 2500.0], rear: [-1300.0, 0.0, 2200.0]}"
    plant.tyre_contact: linear  # linear | one_sided (the wheel may leave the road)
    plant.spring_curve: ''      # force [N] against deflection [m] per axle
    plant.damper_curve: ''      # force [N] against deflection rate [m/s] per axle
    plant.bump_stop: ''         # {clearance: m, stiffness: N/m^exponent, exponent: 1}
    # An FMU as the plant (FMI 2.0 co-simulation, halfcar_sim/fmu_as_plant.py): '' keeps the project's model, e.g.
    # plant.fmu: "{path: /abs/HalfCarPlant.fmu, inputs: {}, outputs: {}, parameters: {plant.M: 1750.0}}"
    plant.fmu: ''
    # The plant's actuators (halfcar_sim/actuator.py): delay, force limit, first-order lag, slew limit.
    actuator.force_limit: 20000.0   # [N]
    actuator.slew_limit: 0.0        # [N/s] (0: off)
    actuator.bandwidth_hz: 0.0      # [Hz] (0: ideal, no lag)
    actuator.delay_steps: 0         # [steps]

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

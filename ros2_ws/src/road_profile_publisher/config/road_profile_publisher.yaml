# Parameters of the road_profile_publisher node (ROS 2 parameter file), the paper's bump:
#   road_profile_publisher --ros-args --params-file config/road_profile_publisher.yaml
road_profile_publisher:
  ros__parameters:
    rate: 1000.0            # [Hz] = the plant rate: one sample per plant step
    preview: 0.1            # [s] samples published ahead of /clock
    duration: 10.0          # [s] last sample time (0: no end)
    type: bump              # flat | bump | sine_sweep | iso8608 | bump_random | csv
    speed: 11.1111111111    # [m/s] 40 km/h (Table 2)
    wheelbase: 2.95         # [m] a + b: the rear input is the front one (a + b)/V later
    bump_height: 0.035      # [m] h (Table 2)
    bump_length: 0.4        # [m] l_b (Table 2)
    bump_position: 5.0      # [m] where the bump starts
    sweep_amplitude: 0.01   # [m]
    sweep_f_start: 0.5      # [Hz]
    sweep_f_end: 5.0        # [Hz]
    sweep_start: 2.0        # [m]
    sweep_span: 100.0       # [m]
    iso_class: B            # ISO 8608 class A-H
    seed: 0
    random_start: -1.0      # [m] < 0: just after the bump (bump_random)
    csv_path: ''            # road file (distance,elevation or time,elevation)

# Fig. 10 (bump_noise) with the instrumented law proposed_iv, the robust estimator of this
# project: its known probe instruments theta, so the sinusoid fed back into u does not bias it.
name: bump_noise_iv
description: the robust law proposed_iv on the bump road with a 0.01 m/s, 50 Hz sinusoid on the measured heave velocity (Fig. 10)
duration: 10.0
road:
  type: bump
  speed: 11.1111111111
noise:
  sine_amplitude: 0.01
  sine_frequency: 50.0
controller:
  law: proposed_iv            # instrumental variables on a known probe (docs/estimation.md)
  regressor: piecewise
  probe_amplitude: [1500.0, 1500.0]   # [N, N m] the multisine added to u_y, u_phi (RMS = value/sqrt(2))
  control_filter: 0.0016              # [s] the control law on states low-passed at 100 Hz (less chattering)
  heave: {filter_k: 0.08, l: 0.1}     # 2 Hz regressor filters, 10 s memory: what the instrument needs
  pitch: {filter_k: 0.08, l: 0.1}

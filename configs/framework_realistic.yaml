# The paper's framework end to end (Fig. 2), the README's main job:
#   collect 38 exciting trajectories of 20 s (free motion: 10 % model error + Stribeck friction,
#   impedance control + NDOB compensation, 100 Hz samples) -> train the fNN (12 tanh units,
#   Bayesian regularisation) on [x, xdot] -> test on the figure-eight of Eq. (9) and a held-out
#   exciting trajectory with all four sources (model error, friction, 22 g payload, Eq. (8)
#   force) -> tau_ext_hat = tau_NDOB - NN(x, xdot), scored against the truth.
#
# Realistic sensing: the controller, the NDOB and the fNN see only what a PHANToM Premium 1.5A
# driver delivers (the ``sensors:`` section), the log keeps the true and the measured state.
# Values, derived from the device's published specifications where there are any:
#   encoder_resolution 1.4e-4 rad/count: the published nominal position resolution of
#     0.03 mm (860 dpi) at the end effector, over the ≈ 0.215 m link (J's largest singular
#     value at the home pose is 0.23 m): 0.03e-3 / 0.215 = 1.4e-4 rad per count;
#   velocity: backward difference of the quantised angles through a 50 Hz first-order filter
#     (the driver's velocity filter is not published; 50 Hz is a typical haptic-loop choice);
#   delay 1 period: the command computed from the sample at t_k reaches the motors at t_k+1;
#   torque_noise 1e-4 N·m (assumed): the current amplifier's noise, of the order of one step
#     of a 12-bit command over the ±0.3 N·m continuous joint torque (1.4 N continuous force
#     at ≈ 0.215 m), not published.
# Run: python -m phantom_ctrl.sim --config configs/framework_realistic.yaml --out out/realistic
experiment: framework
base:
  robot: {name: phantom}
  sim: {dt: 0.001, substeps: 1, log_every: 10, seed: 0}
  estimate: {mass_matrix: 0.001}
  friction: {enabled: true}
  controller: {type: impedance, stiffness: 7.5}
  observers: [ndob]
  sensors:
    encoder_resolution: 1.4e-4   # [rad per count]
    velocity: difference
    velocity_cutoff: 50.0        # [Hz]
    delay: 1                     # [periods]
    torque_noise: 1.0e-4         # [N·m]
  trajectory:
    type: exciting
    n_harmonics: 5
    base_frequency: 0.1   # [Hz]
    v_max: 1.0            # [rad/s]
    a_max: 5.0            # [rad/s^2]
params:
  model_error: 0.1
  n_train: 38
  train_duration: 20.0    # [s]
  test_duration: 20.0     # [s]
  seed: 0
  test_seed: 1000
  # the paper's fNN; type: mlp | cascade; features: [x, xdot] (paper) or add tanh_xdot
  # (with velocity_scale [m/s]) for a smooth velocity sign at the friction step
  model: {type: bayesian, hidden: 12, max_epochs: 1000, validation_fraction: 0.2, n_jobs: 2,
          random_state: 0}

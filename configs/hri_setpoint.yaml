# Beyond the paper (§III-F "Limitations"): set-point regulation with a human push.
#   Train two fNNs with the framework's protocol (impedance + NDOB compensation, free motion,
#   10 % model error + Stribeck friction, targets tau_NDOB, inputs [x, xdot]):
#     fnn_traj: 38 exciting trajectories of 20 s (the paper's fNN)
#     fnn_both: the same plus 12 runs of 20 s of set-point holds (random targets within
#               +-30 mm of the start pose, quintic approaches of 2 s, holds of 2 s)
#   Then regulate the start pose (impedance, K_m = 7.5 N/m) while a human pushes the end
#   effector (ramp 1 s, hold 5 s, release 1 s) along +-x, +-y, +-z at 0.2 N and +x at 0.1 and
#   0.05 N (F/K_m <= 27 mm), under three conditions: ndob, fnn_traj, fnn_both. Every log has
#   the sensorless force F_ext_hat = pinv(J^T) (tau_NDOB - NN) next to the true F_ext.
# Run: python -m phantom_ctrl.sim --config configs/hri_setpoint.yaml --out out/hri_setpoint
experiment: hri_setpoint
base:
  robot: {name: phantom}
  sim: {dt: 0.001, substeps: 1, log_every: 10, seed: 0}
  estimate: {mass_matrix: 0.001}
  friction: {enabled: true}
  controller: {type: impedance, stiffness: 7.5}   # or pd_gravity (Eq. 4)
  observers: [ndob]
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
  seed: 0
  model: {type: bayesian, hidden: 12, max_epochs: 300, validation_fraction: 0.0, random_state: 0}
  holds:
    n_runs: 12
    duration: 20.0        # [s] per run
    approach_time: 2.0    # [s] quintic rest-to-rest approach
    hold_time: 2.0        # [s] at rest
    half_range: 0.03      # [m] target box around the start pose (task space)
    space: task           # or joint (half_range in [rad], clipped to the joint limits)
    seed: 500
  features: [x, xdot]     # the paper's inputs; add tanh_xdot for a smooth velocity sign
  velocity_scale: 0.005   # [m/s] v0 of tanh_xdot
  pushes:
    - {direction: [1, 0, 0], magnitude: 0.2}    # [N]
    - {direction: [-1, 0, 0], magnitude: 0.2}
    - {direction: [0, 1, 0], magnitude: 0.2}
    - {direction: [0, -1, 0], magnitude: 0.2}
    - {direction: [0, 0, 1], magnitude: 0.2}
    - {direction: [0, 0, -1], magnitude: 0.2}
    - {direction: [1, 0, 0], magnitude: 0.1}
    - {direction: [1, 0, 0], magnitude: 0.05}
  t_start: 0.5            # [s]
  t_ramp: 1.0             # [s]
  t_hold: 5.0             # [s]
  t_release: 1.0          # [s]
  duration: 9.0           # [s]
  steady_fraction: 0.4    # last 40 % of the hold is the steady part
  conditions: [ndob, fnn_traj, fnn_both]
  force_damping: 0.01     # [m/rad] lambda_max of the damped pseudo-inverse
  force_threshold: 0.02   # [m/rad] sigma_min below which damping starts

# Collision detection, isolation and reaction on the PHANToM: observer alone (NDOB) vs the separated
#   tau_ext_hat = tau_NDOB - NN(x, xdot). Free exciting motion (10 % model error, Stribeck friction,
#   no compensation): train on 38 x 20 s, calibrate thresholds on a separate 2 min free run, count
#   false alarms on 10 min of free motion, score 300 random contacts on the upper arm / forearm / tip
#   (half-sine/trapezoid, 20-200 ms) per peak force; reaction: figure-eight into a stiff wall.
# Run: python -m phantom_ctrl.sim --config configs/collision_detection.yaml --out out/collision
experiment: collision_detection
base:
  robot: {name: phantom}
  sim: {dt: 0.001, substeps: 1, log_every: 10, seed: 0}
  estimate: {mass_matrix: 0.001}
  friction: {enabled: true}
  controller: {type: impedance, stiffness: 7.5}
  observers: [ndob]
  trajectory: {type: exciting, n_harmonics: 5, base_frequency: 0.1, v_max: 1.0, a_max: 5.0}
  compensation: {source: none}
params:
  model_error: 0.1
  n_train: 38
  train_duration: 20.0
  calib_duration: 120.0
  free_duration: 600.0
  n_collisions: 300
  peak_forces: [0.05, 0.1, 0.2, 0.4, 0.8, 1.6]
  skip_s: 0.2
  seed: 0
  sites:
  - frame: a_forearm
    offset: [0.0, 0.0, 0.0]
  - frame: ee
    offset: [0.0, 0.0, 0.0]
  model: {type: bayesian, hidden: 12, max_epochs: 300, random_state: 0}
  wall_point: [0.0, 0.01, 0.0]
  wall_normal: [0.0, -1.0, 0.0]
  wall_stiffness: 20000.0
  reaction_stiffness: 200.0
  reaction_damping: 0.005

# Learning curve: the fNN trained on the first 1, 2, 4, 8, 16, 38 exciting trajectories of one batch.
#   collect 38 exciting trajectories of 20 s (free motion: 10 % model error + Stribeck friction,
#   impedance control + NDOB compensation, 100 Hz samples) -> train the fNN (12 tanh units,
#   Bayesian regularisation) on [x, xdot] -> test on the figure-eight of Eq. (9) and a held-out
#   exciting trajectory with all four sources (model error, friction, 22 g payload, Eq. (8)
#   force) -> tau_ext_hat = tau_NDOB - NN(x, xdot), scored against the truth.
# Run: python -m phantom_ctrl.sim --config configs/framework.yaml --out out/framework
experiment: learning_curve
base:
  robot: {name: phantom}
  sim: {dt: 0.001, substeps: 1, log_every: 10, seed: 0}
  estimate: {mass_matrix: 0.001}
  friction: {enabled: true}
  controller: {type: impedance, stiffness: 7.5}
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
  test_duration: 20.0     # [s]
  seed: 0
  test_seed: 1000
  model: {type: bayesian, hidden: 12, max_epochs: 300, validation_fraction: 0.0, random_state: 0}
  sizes: [1, 2, 4, 8, 16, 38]     # numbers of training trajectories

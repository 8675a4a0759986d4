# Generalisation of the learned separation (figure-eight 1x/2x/4x, exciting at 0.3 Hz, figure-eight
# at the edge of the training workspace), trained on the paper's data and with wider coverage.
# Run: python -m phantom_ctrl.sim --config configs/generalisation.yaml --out out/generalisation
experiment: generalisation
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
params:
  model_error: 0.1
  n_train: 38
  train_duration: 20.0    # [s]
  test_duration: 20.0     # [s]
  seed: 0
  test_seed: 1000
  model: {type: bayesian, hidden: 12, max_epochs: 1000, validation_fraction: 0.2, random_state: 0}
  speeds: [1.0, 2.0, 4.0]          # figure-eight speed factors (period 5 s / factor)
  exciting_base_frequency: 0.3     # [Hz]
  edge_q0_offset: [0.3, 0.3, -0.3] # [rad] start pose of the displaced figure-eight vs home
  # remedy: 12 more exciting trajectories covering higher speeds and a wider workspace
  remedy_n_train: 12
  remedy_base_frequency: 0.3       # [Hz]
  remedy_v_max: 2.0                # [rad/s]
  remedy_a_max: 10.0               # [rad/s^2]
  remedy_half_range: 0.7           # [rad]

# Separation under realistic sensing (the REPORT's sensing table): the framework end to end at
# each sensing level - ideal (exact state and torque), the PHANToM-realistic sensors of
# configs/framework_realistic.yaml (whose base this is; the values and where they come from are
# explained there), every term 10x coarser at once, and each term alone 10x coarser (encoder
# quantum x10, velocity cutoff /10, delay x10, torque noise x10) to show which breaks first.
# Run: python -m phantom_ctrl.sim --config configs/sensing.yaml --out out/sensing
experiment: sensing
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
  factor: 10.0            # how much coarser the coarse levels are
  single_terms: true      # also each term alone

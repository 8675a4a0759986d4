# A seeded random exciting trajectory (finite Fourier series in joint space, 20 s), otherwise
# as figure_eight.yaml: impedance + NDOB compensation, 10 % model error, Stribeck friction.
robot:
  name: phantom
sim:
  duration: 2.0   # [s] (quick variant)
  seed: 0
estimate:
  model_error: 0.1
  mass_matrix: 0.001
observers: [ndob]
compensation:
  source: observer
  observer: ndob
trajectory:
  type: exciting
  n_runs: 1
  n_harmonics: 5
  base_frequency: 0.1   # [Hz]
  v_max: 1.0            # [rad/s]
  a_max: 5.0            # [rad/s^2]
  seed: 1

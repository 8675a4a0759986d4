# The paper's framework (Fig. 2) on a Franka Panda (example-robot-data, fingers locked), position impedance at
#   panda_hand_tcp:
#   collect exciting trajectories around the home posture (free motion: 10 % error on S and g,
#   Stribeck friction, NDOB compensation) -> train the fNN on [x, xdot] -> test on the
#   figure-eight and a held-out exciting trajectory with a 1 kg payload weight and the Eq. (8)
#   force x 20 at the end effector -> tau_ext_hat = tau_NDOB - NN(x, xdot).
# Run: python -m phantom_ctrl.sim --config configs/panda_framework.yaml --out out/panda_framework
# Gains (see the report / ImpedanceController docstring):
#   K_m = 300 N/m, D_m = 50 N s/m (about critical for the 0.9-4.9 kg task inertia at home);
#   null space: K_null = 100 diag(M(q_home)) [N m/rad], D_null = 20 diag(M(q_home))
#   [N m s/rad]: a 10 rad/s, about critically damped posture loop that holds the free
#   orientation, so the configuration stays a function of x (what NN(x, xdot) needs);
#   NDOB: M_hat = true M(q) (estimate.mass_matrix: null), Y = 80 M(q_home) [N m s/rad], so
#   L = Y M(q)^-1 = 80 I s^-1 at home (eigenvalues 26-243 s^-1 within +-0.3 rad of it;
#   explicit Euler needs < 2000).
experiment: framework
base:
  robot: {name: panda, ee_frame: panda_hand_tcp}  # q0 default: [0, -0.785, 0, -2.356, 0, 1.571, 0.785] rad
  sim: {dt: 0.001, substeps: 1, log_every: 10, seed: 0}
  estimate: {model_error: 0.1, mass_matrix: null}
  friction:
    enabled: true
    Fc: [0.5, 0.5, 0.5, 0.5, 0.1, 0.1, 0.05]        # [N m]
    Fs: [0.6, 0.6, 0.6, 0.6, 0.12, 0.12, 0.06]      # [N m]
    Fv: [0.5, 0.5, 0.5, 0.5, 0.1, 0.1, 0.05]        # [N m s/rad]
    vs: [0.02, 0.02, 0.02, 0.02, 0.02, 0.02, 0.02]  # [rad/s]
    smooth_velocity: 0.05                     # [rad/s] tanh instead of sign (stable at 1 kHz)
  controller:
    type: impedance
    stiffness: 300.0      # [N/m]
    damping: 50.0         # [N s/m]
    null_space:
      stiffness: [53.0, 155.0, 98.0, 96.0, 4.3, 5.4, 0.67]   # [N m/rad] 100 diag(M(q_home))
      damping: [10.6, 31.0, 19.7, 19.1, 0.87, 1.09, 0.134]   # [N m s/rad] 20 diag(M(q_home))
  observers:
    - name: ndob
      params:
        Y:   # 80 M(q_home) [N m s/rad]
          - [42.42, -1.8, 38.74, 0.13, 4.32, 0.13, -0.54]
          - [-1.8, 124.31, -1.55, -55.73, -1.02, -3.34, 0.03]
          - [38.74, -1.55, 78.77, -1.14, 3.88, 0.05, -0.4]
          - [0.13, -55.73, -1.14, 76.49, 1.88, 10.33, -0.1]
          - [4.32, -1.02, 3.88, 1.88, 3.47, 0.07, 0.02]
          - [0.13, -3.34, 0.05, 10.33, 0.07, 4.34, -0.13]
          - [-0.54, 0.03, -0.4, -0.1, 0.02, -0.13, 0.54]
  trajectory:
    type: exciting
    half_range: 0.3       # [rad] around the home posture
    n_harmonics: 5
    base_frequency: 0.1   # [Hz]
    v_max: 0.5            # [rad/s]
    a_max: 2.0            # [rad/s^2]
    margin: 0.05          # [rad]
params:
  model_error: 0.1
  n_train: 16
  train_duration: 10.0    # [s]
  test_duration: 10.0     # [s]
  seed: 0
  test_seed: 1000
  skip_s: 1.5             # [s] the start-up posture transient is not a function of x
  payload_mass: 1.0       # [kg]
  fourier_scale: 20.0     # Eq. (8) x 20: amplitudes 2, 3, 1 N
  model: {type: bayesian, hidden: 12, max_epochs: 200, validation_fraction: 0.0, random_state: 0}

# The paper's framework (Fig. 2) on a UR5 (example-robot-data), position impedance at tool0:
#   collect exciting trajectories around the home posture (free motion: 10 % error on S and g,
#   Stribeck friction, NDOB compensation) -> train the fNN on [x, xdot] -> test on the
#   figure-eight and a held-out exciting trajectory with a 1 kg payload weight and the Eq. (8)
#   force x 20 at the end effector -> tau_ext_hat = tau_NDOB - NN(x, xdot).
# Run: python -m phantom_ctrl.sim --config configs/ur5_framework.yaml --out out/ur5_framework
# Gains (see the report / ImpedanceController docstring):
#   K_m = 500 N/m, D_m = 100 N s/m (about critical for the 3.4-8 kg task inertia at home);
#   null space: K_null = 100 diag(M(q_home)) [N m/rad], D_null = 20 diag(M(q_home))
#   [N m s/rad]: a 10 rad/s, about critically damped posture loop that holds the free
#   orientation, so the configuration stays a function of x (what NN(x, xdot) needs);
#   NDOB: M_hat = true M(q) (estimate.mass_matrix: null), Y = 80 M(q_home) [N m s/rad], so
#   L = Y M(q)^-1 = 80 I s^-1 at home (eigenvalues 47-165 s^-1 within +-0.3 rad of it).
experiment: framework
base:
  robot: {name: ur5, ee_frame: tool0}   # q0 default: [0, -1.57, 1.57, -1.57, -1.57, 0] rad
  sim: {dt: 0.001, substeps: 1, log_every: 10, seed: 0}
  estimate: {model_error: 0.1, mass_matrix: null}
  friction:
    enabled: true
    Fc: [1.0, 1.0, 0.8, 0.2, 0.2, 0.1]        # [N m]
    Fs: [1.2, 1.2, 1.0, 0.25, 0.25, 0.12]     # [N m]
    Fv: [1.0, 1.0, 0.8, 0.2, 0.2, 0.1]        # [N m s/rad]
    vs: [0.02, 0.02, 0.02, 0.02, 0.02, 0.02]  # [rad/s]
    smooth_velocity: 0.05                     # [rad/s] tanh instead of sign (stable at 1 kHz)
  controller:
    type: impedance
    stiffness: 500.0      # [N/m]
    damping: 100.0        # [N s/m]
    null_space:
      stiffness: [105.0, 262.0, 85.0, 24.0, 25.0, 1.7]   # [N m/rad] 100 diag(M(q_home))
      damping: [21.0, 52.0, 17.0, 4.8, 5.1, 0.34]   # [N m s/rad] 20 diag(M(q_home))
  observers:
    - name: ndob
      params:
        Y:   # 80 M(q_home) [N m s/rad]
          - [83.7, -32.68, 0.0, 0.0, -0.02, -1.37]
          - [-32.68, 209.76, 68.1, 19.85, 0.0, 0.0]
          - [0.0, 68.1, 68.06, 19.85, 0.0, 0.0]
          - [0.0, 19.85, 19.85, 19.29, 0.0, 0.0]
          - [-0.02, 0.0, 0.0, 0.0, 20.26, 0.0]
          - [-1.37, 0.0, 0.0, 0.0, 0.0, 1.37]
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

# A real Franka Panda's logs (docs/learn_from_logs.md, "a real arm, step by step"):
#   python -m phantom_ctrl.learn --config configs/learn_panda.yaml --log train.csv --out DIR
# then Estimator.load(DIR).update(t, q, tau, v) online. Physics first, then learning for what
# physics misses:
#   1. identify: base parameters of the URDF's joint-torque regressor + per-joint viscous,
#      Coulomb tanh(v / 0.02 rad/s) and offset friction on the training data (zero-phase 10 Hz
#      filtering, WLS, physically consistent by the SDP);
#   2. the NDOB replayed on the identified model (friction included);
#   3. a Bayesian fNN on joint-space inputs [q, qdot, tanh(qdot / 0.02 rad/s)] learns what the
#      identified model leaves; its std is calibrated on the last 15 % of each training
#      segment (held out in time, not random rows next to training rows).
robot: {name: panda, ee_frame: panda_hand_tcp}   # example-robot-data, fingers locked
estimate: {model_error: 0.0, mass_matrix: null}  # the URDF as given; M_hat = its M(q)
observers:
  - name: ndob
    params:
      method: implicit   # L = Y M(q)^-1 varies over a wide-range log (up to ~3000 s^-1 at
                         # q = 0): implicit Euler is stable for any gain
      Y:   # 80 M(q_home) [N m s/rad] of the URDF (L = Y M^-1 = 80 I s^-1 at home)
        - [42.42, -1.8, 38.74, 0.13, 4.32, 0.13, -0.54]
        - [-1.8, 124.31, -1.55, -55.73, -1.02, -3.34, 0.03]
        - [38.74, -1.55, 78.77, -1.14, 3.88, 0.05, -0.4]
        - [0.13, -55.73, -1.14, 76.49, 1.88, 10.33, -0.1]
        - [4.32, -1.02, 3.88, 1.88, 3.47, 0.07, 0.02]
        - [0.13, -3.34, 0.05, 10.33, 0.07, 4.34, -0.13]
        - [-0.54, 0.03, -0.4, -0.1, 0.02, -0.13, 0.54]
torque: measured        # tau_cmd_i hold the joint torque sensors' tau_J
add_gravity: false      # true for Franka's commanded tau_d (gravity excluded)
identify:
  cutoff: 10.0          # [Hz] zero-phase Butterworth, velocities and parallel filtering
  method: wls
  trim_s: 0.1           # [s]
  decimate: 5
  viscous: true
  coulomb: true
  offset: true
  smooth_velocity: 0.02 # [rad/s]
  consistent: true
model:
  type: bayesian
  hidden: 16
  max_epochs: 200
  features: [q, qdot, tanh_qdot]
  joint_velocity_scale: 0.02   # [rad/s]
  random_state: 0
calibration: 0.15       # std calibrated on the last 15 % of each training segment
dt: 0.001               # [s] resampled onto 1 kHz
max_gap: 10             # [control periods] dropouts up to 10 ms are interpolated
skip_s: 0.2             # [s]
min_segment_s: 0.5      # [s]
train_every: 5          # training rows at 200 Hz

# A real Franka Panda's logs (docs/learn_from_logs.md, "a real arm, step by step"):
#   python -m phantom_ctrl.learn --config configs/learn_panda.yaml --log train.csv --out DIR
# then Estimator.load(DIR).update(t, q, tau, v) online. Physics first, then learning for what
# physics misses:
#   1. identify: base parameters of the URDF's joint-torque regressor + per-joint viscous,
#      Coulomb tanh(v / eps) and offset friction on the training data (zero-phase 10 Hz
#      filtering, WLS, physically consistent by the SDP; eps the best of a few values);
#   2. the NDOB replayed on the identified model (friction included);
#   3. one small Bayesian network per joint on that joint's [qdot, tanh(qdot / 0.02 rad/s)]
#      learns what the identified model leaves (the friction's shape); its inputs are clipped
#      to the training range, and its std is calibrated on the last 15 % of each training
#      segment (held out in time, not random rows next to training rows).
robot: {name: panda, ee_frame: panda_hand_tcp}   # example-robot-data, fingers locked
estimate: {model_error: 0.0, mass_matrix: null}  # the URDF as given; M_hat = its M(q)
observers:
  - name: ndob
    params:
      method: implicit   # L = Y M(q)^-1 varies over a wide-range log (up to ~3000 s^-1 at
                         # q = 0): implicit Euler is stable for any gain
      Y:   # 20 M(q_home) [N m s/rad] of the URDF: L = Y M^-1 = 20 I s^-1 at home, a 50 ms
           # time constant. A lower bandwidth than the framework's 80 (configs/
           # panda_framework.yaml): the logged velocity is filtered (it lags) and the torque
           # noisy, and the observer passes both at its bandwidth; contacts and pushes still
           # show in tau_ext_hat within ~0.1 s.
        - [10.61, -0.45, 9.685, 0.0325, 1.08, 0.0325, -0.135]
        - [-0.45, 31.08, -0.3875, -13.93, -0.255, -0.835, 0.0075]
        - [9.685, -0.3875, 19.69, -0.285, 0.97, 0.0125, -0.1]
        - [0.0325, -13.93, -0.285, 19.12, 0.47, 2.583, -0.025]
        - [1.08, -0.255, 0.97, 0.47, 0.8675, 0.0175, 0.005]
        - [0.0325, -0.835, 0.0125, 2.583, 0.0175, 1.085, -0.0325]
        - [-0.135, 0.0075, -0.1, -0.025, 0.005, -0.0325, 0.135]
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
  smooth_velocity: [0.005, 0.01, 0.02, 0.05, 0.1]  # [rad/s] eps of tanh(v / eps): the best fit
  consistent: true
model:
  type: bayesian
  structure: joint      # one network per joint on its own inputs (friction's shape is per joint)
  hidden: 4             # tanh units per joint
  max_epochs: 200
  features: [qdot, tanh_qdot]
  joint_velocity_scale: 0.02   # [rad/s]
  clip_inputs: true     # outside its training range a network holds its edge value
  validation_fraction: 0.0     # the std is calibrated in time instead (calibration)
  random_state: 0
calibration: 0.15       # std calibrated on the last 15 % of each training segment
topic: /joint_states    # sensor_msgs/msg/JointState in ROS 2 bags (names panda_joint1..7)
dt: 0.001               # [s] resampled onto 1 kHz
max_gap: 10             # [control periods] dropouts up to 10 ms are interpolated
skip_s: 0.2             # [s]
min_segment_s: 0.5      # [s]
train_every: 5          # training rows at 200 Hz

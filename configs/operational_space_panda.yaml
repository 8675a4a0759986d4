# Operational-space control (controller.type: operational_space) of the figure-eight on a
# Franka Panda (example-robot-data, fingers locked), position task at panda_hand_tcp:
#   tau = J^T Lambda(q) (xdd_d - Jdot qd + K_d e_dot + K_p e) + S_hat qd + g_hat + tau_null,
#   Lambda = (J M_hat^-1 J^T + mu I)^-1 (damped near singularities, lambda = 1e-2 m),
# gains per unit task mass (the same numbers as on the PHANToM); the null-space posture term
# (dynamically consistent: no end-effector acceleration) holds the four free directions, its
# gains derived from diag M(q0) at the start posture; 10 % error on S and g, Stribeck friction,
# NDOB compensation (its gain derived from M_hat(q0)).
# Run: python -m phantom_ctrl.sim --config configs/operational_space_panda.yaml --out out/osc_panda
robot:
  name: panda
  ee_frame: panda_hand_tcp  # q0 default: the home posture
sim:
  duration: 10.0      # [s] two periods of the figure-eight
  dt: 0.001           # [s]
  log_every: 10       # 100 Hz log
estimate:
  model_error: 0.1
friction:
  enabled: true
controller:
  type: operational_space
  natural_frequency: 20.0   # w_n [rad/s]: K_p = 400 1/s^2, K_d = 40 1/s
  damping_ratio: 1.0
observers: [ndob]
compensation:
  source: observer
  observer: ndob
trajectory:
  type: figure_eight
  R: 0.02             # [m]
  period: 5.0         # [s]

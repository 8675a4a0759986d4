# Operational-space control (controller.type: operational_space) of the figure-eight of Eq. (9)
# on the PHANToM Premium 1.5A at 1 kHz:
#   tau = J^T Lambda(q) (xdd_d - Jdot qd + K_d e_dot + K_p e) + S_hat qd + g_hat,
#   Lambda = (J M_hat^-1 J^T)^-1,
# gains per unit task mass (K_p = w_n^2 [1/s^2], K_d = 2 zeta w_n [1/s]), on the estimate
# model with its own M(q) (not the paper's constant 1e-3 I: Lambda needs the arm's inertia),
# 10 % error on S and g, Stribeck friction, NDOB compensation.
# Run: python -m phantom_ctrl.sim --config configs/operational_space_phantom.yaml --out out/osc
robot:
  name: phantom
sim:
  duration: 10.0      # [s] two periods of the figure-eight
  dt: 0.001           # [s] control period (1 kHz)
  log_every: 10       # 100 Hz log
estimate:
  model_error: 0.1    # S_hat = 0.9 S, g_hat = 0.9 g
  mass_matrix: null   # M_hat = the estimate's own M(q)
friction:
  enabled: true       # Table I values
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

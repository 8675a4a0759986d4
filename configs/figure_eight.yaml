# Figure-eight of Eq. (9) (R = 0.02 m, t1 = 5 s) on the PHANToM Premium 1.5A at 1 kHz,
# impedance control (Eq. 3, Table I gains) with NDOB compensation (Eq. 7), 10 % model error,
# Stribeck friction (Eq. 5, Table I). Run: python -m phantom_ctrl.sim --config configs/figure_eight.yaml
robot:
  name: phantom
sim:
  duration: 20.0      # [s]
  dt: 0.001           # [s] control period (1 kHz)
  substeps: 1
  log_every: 10       # 100 Hz log
  seed: 0
estimate:
  model_error: 0.1    # S_hat = 0.9 S, g_hat = 0.9 g
  mass_matrix: 0.001  # M_hat = 1e-3 I [kg m^2]
friction:
  enabled: true       # Table I values
controller:
  type: impedance
  stiffness: 7.5      # K_m [N/m]
observers: [ndob]
compensation:
  source: observer
  observer: ndob
trajectory:
  type: figure_eight
  R: 0.02             # [m]
  period: 5.0         # [s]

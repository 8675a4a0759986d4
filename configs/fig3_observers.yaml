# Fig. 3: NDOB, GMO, ESO (velocity and position) and DKF track a constant 22 g payload along the
# device y-axis, switched on at 0.5 s while the robot holds its set point (home pose).
# Gains: NDOB Table I (Y = 9.58e-2 I, M_hat = 1e-3 I -> L = 95.8 1/s); the others at their
# defaults, which match the NDOB's -3 dB bandwidth (95.8 rad/s).
experiment: fig3_observers
base:
  sim:
    duration: 1.5        # [s]
    log_every: 1         # 1 kHz log, to resolve a ~10 ms rise time
  estimate:
    model_error: 0.0
    mass_matrix: 0.001
  friction:
    enabled: false
  observers: [ndob, gmo, eso, eso_position, dkf]
  compensation:
    source: observer
    observer: ndob
  trajectory:
    type: setpoint
params:
  payload_mass: 0.022    # [kg]
  t_step: 0.5            # [s]

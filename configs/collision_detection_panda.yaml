# Collision detection, isolation and reaction on the Panda: observer alone (NDOB) vs the separated
#   tau_ext_hat = tau_NDOB - NN(x, xdot). Free exciting motion around home (10 % model error,
#   Stribeck friction, no compensation): train, calibrate thresholds on a separate 2 min free run,
#   count false alarms on 10 min of free motion, score 400 random contacts on links 4-7
#   (half-sine/trapezoid, 20-200 ms) per peak force; reaction: a clamping approach into a stiff wall.
# Run: python -m phantom_ctrl.sim --config configs/collision_detection_panda.yaml --out out/collision_panda
experiment: collision_detection
base:
  robot: {name: panda, ee_frame: panda_hand_tcp}
  sim: {dt: 0.001, substeps: 1, log_every: 10, seed: 0}
  estimate: {model_error: 0.1, mass_matrix: null}
  friction:
    enabled: true
    Fc: [0.5, 0.5, 0.5, 0.5, 0.1, 0.1, 0.05]
    Fs: [0.6, 0.6, 0.6, 0.6, 0.12, 0.12, 0.06]
    Fv: [0.5, 0.5, 0.5, 0.5, 0.1, 0.1, 0.05]
    vs: [0.02, 0.02, 0.02, 0.02, 0.02, 0.02, 0.02]
    smooth_velocity: 0.05
  controller:
    type: impedance
    stiffness: 300.0
    damping: 50.0
    null_space:
      stiffness: [53.0, 155.0, 98.0, 96.0, 4.3, 5.4, 0.67]
      damping: [10.6, 31.0, 19.7, 19.1, 0.87, 1.09, 0.134]
  observers:
  - name: ndob
    params:
      Y:
      - [42.42, -1.8, 38.74, 0.13, 4.32, 0.13, -0.54]
      - [-1.8, 124.31, -1.55, -55.73, -1.02, -3.34, 0.03]
      - [38.74, -1.55, 78.77, -1.14, 3.88, 0.05, -0.4]
      - [0.13, -55.73, -1.14, 76.49, 1.88, 10.33, -0.1]
      - [4.32, -1.02, 3.88, 1.88, 3.47, 0.07, 0.02]
      - [0.13, -3.34, 0.05, 10.33, 0.07, 4.34, -0.13]
      - [-0.54, 0.03, -0.4, -0.1, 0.02, -0.13, 0.54]
  trajectory: {type: exciting, half_range: 0.3, n_harmonics: 5, base_frequency: 0.1, v_max: 0.5, a_max: 2.0,
    margin: 0.05}
  compensation: {source: none}
params:
  model_error: 0.1
  # 48 distinct training trajectories at a wider excitation (0.4 rad) than the others' 0.3 rad,
  # 24 hidden units: on 200 s of held-out free motion (seed 5000) the separated residual's
  # RMS fell on every joint (joints 1-4: 0.091/0.074/0.117/0.101 -> 0.073/0.050/0.097/0.075
  # N·m) and its max on 5 of 7 (16 runs at 0.3 rad, 12 units before)
  n_train: 48
  train_half_range: 0.4
  train_duration: 20.0
  # 2 min of calibration: with 4 min the zero-false-alarm multiple fell (2.25 -> 1.55) but its
  # thresholds sat at the free motion's maxima and alarmed 0.6 /min on 200 s of other free
  # motion (seed 5000; the 2 min ones: 0 /min)
  calib_duration: 120.0
  free_duration: 600.0
  n_collisions: 400
  # a ladder up to where the observer alone reaches 95 % (about x1.4 a step from 8 N)
  peak_forces: [2.0, 4.0, 8.0, 11.0, 16.0, 23.0, 32.0, 45.0]
  # 2-3 s between contacts: after a heavy contact joint 7's residual stays over its threshold
  # for up to 3.9 s (the detector stays disarmed), so with 0.8-1.2 s gaps 15 % of the contacts
  # started blind and the rate measured the previous contact's aftermath, not the detector
  gap: [2.0, 3.0]
  skip_s: 1.5
  seed: 0
  # contacts on the link surfaces: 5 points per link on links 4-7 drawn (seed 11) on the URDF's
  # collision meshes (link 7: flange, hand and fingers), each at least 4 cm from its own joint's
  # axis (a force there gives that joint a lever; the points near the axis are end caps over
  # the joint housings); each contact pushes into the surface within 45 deg of the inward
  # normal (a friction cone, mu = 1), in the link's axes
  surface_sites: {links: [4, 5, 6, 7], per_link: 5, seed: 11, min_axis_distance: 0.04}
  push_cone_deg: 45.0
  # isolation: contact-point fit on 300 candidate points per link 1-7 (seed 1: not the contact
  # sites' draw); the last-significant-joint rule is scored alongside. The fitted force is not
  # constrained to push into the surface: over candidate seeds 1-5 that constraint changed the
  # accuracy by < 0.2 points (82.5 vs 82.4 % observer, 89.4 vs 89.3 % separated)
  isolation: contact_fit
  fit_per_link: 300
  fit_seed: 1
  fit_unilateral: false
  # contact torques at the true configuration (NumPy engine, 3-4 min more): lowered on the
  # reference, a 45 N push that moves the arm away acted up to 170 % off J_site(q)^T F
  lowering: exact
  model: {type: bayesian, hidden: 24, max_epochs: 200, random_state: 0}
  # each detector at its own smallest zero-false-alarm multiple: steps of 0.05 up to 2
  multipliers: [0.6, 0.8, 0.9, 1.0, 1.05, 1.1, 1.15, 1.2, 1.25, 1.3, 1.35, 1.4, 1.45, 1.5, 1.55,
    1.6, 1.65, 1.7, 1.75, 1.8, 1.85, 1.9, 1.95, 2.0, 2.25, 2.5, 2.75, 3.0]
  # reaction: a clamping collision. The reference runs straight into a stiff wall 3 cm from the
  # start at 0.25 m/s (the ISO 10218-1 reduced speed for collaborative operation) and ends 3 cm
  # past it, so without a reaction the arm keeps pressing (300 N/m x 3 cm = 9 N static); the
  # 3 cm approach exceeds the 1.6 cm the reference needs to reach its speed at 2 m/s^2
  reaction_motion: approach
  approach_speed: 0.25
  approach_accel: 2.0
  approach_overshoot: 0.03
  impact_window_s: 0.1
  wall_point: [0.0, 0.03, 0.0]
  wall_normal: [0.0, -1.0, 0.0]
  wall_stiffness: 20000.0
  reaction_duration: 2.0
  reaction_damping: 5.0

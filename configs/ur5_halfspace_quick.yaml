# (quick, 6 s) A UR5 (example-robot-data) follows a figure-eight of Eq. (9), scaled to the
# arm (R = 0.1 m: 0.1 m wide, 0.2 m long, blended in over 1 s), into a stiff half-space:
# the wall y > 0.279 m of the base frame, 0.17 m beside the start, so the desired path runs
# 30 mm into it. NDOB compensation (the paper's condition 1): the compensation cancels the
# wall's push and the arm presses on. The 3D replay of this run shows another robot against
# an obstacle:
#   python -m phantom_ctrl.sim --config ur5_halfspace_quick --out out/ur5_halfspace
#   python -m phantom_ctrl.viz --log out/ur5_halfspace/log.parquet --html ur5_halfspace.html
# Gains as configs/ur5_framework.yaml (K_m = 500 N/m, D_m = 100 N s/m, null-space posture
# loop, NDOB Y = 80 M(q_home)); 10 % model error, Stribeck friction.
robot: {name: ur5, ee_frame: tool0}   # q0 default: [0, -1.57, 1.57, -1.57, -1.57, 0] rad
sim: {duration: 6.0, dt: 0.001, substeps: 1, log_every: 10, seed: 0}
estimate: {model_error: 0.1, mass_matrix: null}
friction:
  enabled: true
  Fc: [1.0, 1.0, 0.8, 0.2, 0.2, 0.1]        # [N m]
  Fs: [1.2, 1.2, 1.0, 0.25, 0.25, 0.12]     # [N m]
  Fv: [1.0, 1.0, 0.8, 0.2, 0.2, 0.1]        # [N m s/rad]
  vs: [0.02, 0.02, 0.02, 0.02, 0.02, 0.02]  # [rad/s]
  smooth_velocity: 0.05                     # [rad/s]
controller:
  type: impedance
  stiffness: 500.0      # [N/m]
  damping: 100.0        # [N s/m]
  null_space:
    stiffness: [105.0, 262.0, 85.0, 24.0, 25.0, 1.7]   # [N m/rad]
    damping: [21.0, 52.0, 17.0, 4.8, 5.1, 0.34]        # [N m s/rad]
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
compensation: {source: observer, observer: ndob}
trajectory: {type: figure_eight, R: 0.1, period: 5.0, ramp_time: 1.0}
disturbances:
  - type: virtual_fixture
    shape: halfspace
    point: [0.0, 0.279, 0.0]   # [m] base frame (the start is at y = 0.109 m)
    normal: [0.0, -1.0, 0.0]   # the free side: y < 0.279 m
    stiffness: 1500.0          # [N/m]
    damping: 20.0              # [N s/m]

# (quick, 3 s) A realistic proxy of a real Franka Panda log, to develop the learner of the internal
# disturbance (model error + friction) against while the real log is held out.
#
#   python -m phantom_ctrl.sim --config configs/real_like_panda.yaml --out out/real_like_panda
#   (--set params.duration=3 for a short one; configs/real_like_panda_quick.yaml is 3 s)
#
# writes out/real_like_panda/real_like_panda.csv (t [s], q_i [rad], v_i [rad/s], tau_cmd_i
# [N m] = the MEASURED joint torque), real_like_panda_truth.parquet (per row the true state,
# q_ddot, applied torque, sensor noise, friction, tau_int relative to the URDF model, tau_ext = 0),
# metrics.json/.md and REPORT.md (with a least-squares sanity check).
#
# The true plant: the example-robot-data Panda (fingers locked) with every body's mass, centre
# of mass (in radii of gyration) and rotational inertia perturbed by 20-30 % (seeded,
# physically consistent), a 0.8 kg box-shaped load on the flange (panda_link8), the asymmetric
# friction below; the controller only knows the URDF model (PD + inverse dynamics of the
# reference, Franka-like joint gains). Sensors: 19-bit encoders, velocity from the angles'
# differences through a 100 Hz first-order filter, torque sensor noise 0.05-0.08 N m.
# The logger: +-0.05 ms stamp jitter, four stalls dropping 5, 5, 6, 8 samples (intervals of
# about 6, 6, 7, 9 ms), the first sample written twice.
experiment: real_like_panda
base:
  robot: {name: panda, backend: pinocchio}
  sim: {dt: 0.001, seed: 0}
  friction:
    # Panda-like levels (cf. Gaz et al. 2019, RA-L: sigmoid fits of 0.3-1.3 N m, asymmetric
    # and offset); the smooth sign is wider than the LS check's tanh(v / 0.02).
    Fc:          [0.25, 0.40, 0.30, 0.55, 0.40, 0.15, 0.25]   # [N m] for v > 0
    Fc_negative: [0.30, 0.46, 0.26, 0.68, 0.44, 0.13, 0.28]   # [N m] for v < 0
    Fs:          [0.32, 0.50, 0.38, 0.70, 0.50, 0.19, 0.32]   # [N m] static, v > 0
    Fs_negative: [0.38, 0.58, 0.33, 0.85, 0.55, 0.17, 0.36]   # [N m] static, v < 0
    Fv:          [0.20, 0.25, 0.20, 0.25, 0.10, 0.10, 0.05]   # [N m s/rad]
    vs:          [0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05]   # [rad/s] Stribeck velocity
    offset:      [0.05, -0.12, 0.08, -0.10, 0.04, -0.03, 0.02]  # [N m]
    smooth_velocity: 0.08                                      # [rad/s] tanh(v / 0.08)
  sensors:
    encoder_resolution: 1.1984e-05   # [rad per count] 2 pi / 2^19
    velocity: difference
    velocity_cutoff: 100.0           # [Hz]
  trajectory:
    # one wide-range series: every joint over 1.6-2.3 rad, peak |v| 1.8 rad/s, within the
    # joint limits (box = centre +- half_range, clipped to the limits, minus the margin)
    type: exciting
    q_center: [0.0, 0.0, 0.0, -1.65, 0.0, 1.85, 0.0]   # [rad]
    half_range: [1.6, 1.45, 1.6, 1.45, 1.6, 1.7, 1.6]  # [rad]
    n_harmonics: 4
    base_frequency: 0.1   # [Hz]
    v_max: 2.0            # [rad/s] (x 0.9 safety)
    a_max: 8.0            # [rad/s^2]
    margin: 0.1           # [rad]
    seed: 10
params:
  duration: 3.0           # [s] (quick variant, used by the tests)
  plant:
    spread: [0.2, 0.3]    # relative perturbation of every body's mass, COM, inertia
    seed: 0
    load: {mass: 0.8, frame: panda_link8, offset: [0.01, -0.015, 0.05], size: [0.08, 0.08, 0.1]}  # [kg], [m]
  controller:
    stiffness: [600.0, 600.0, 600.0, 600.0, 250.0, 150.0, 50.0]   # [N m/rad]
    damping: [50.0, 50.0, 50.0, 50.0, 30.0, 25.0, 15.0]           # [N m s/rad]
  torque_noise: [0.08, 0.08, 0.08, 0.08, 0.05, 0.05, 0.05]       # [N m] std
  noise_seed: 0
  stamps: {jitter: 5.0e-05, dropped: [5, 5, 6, 8], repeat_first: true, seed: 0}  # [s], [samples]
  check: {fraction: 0.8, cutoff: 20.0, order: 4, coulomb_velocity: 0.02, stride: 4}  # [-], [Hz], [-], [rad/s], [-]

experiment: sample_log
base:
  robot:
    name: phantom
    backend: auto
    urdf: null
    ee_frame: null
    task_frame: null
    q0: null
    joints: null
    locked: {}
    base:
      type: fixed
      pose: null
    inertia: warn
  sim:
    duration: 20.0
    dt: 0.001
    substeps: 1
    integrator: semi_implicit_euler
    log_every: 10
    seed: 0
    saturate: false
    divergence_margin: 1.0
    engine: auto
    threads: 1
  estimate:
    model_error: 0.1
    mass_matrix: 0.001
    perturbation: null
    identified: null
    friction: null
  friction:
    enabled: true
    Fc: null
    Fs: null
    Fv: null
    vs: null
    smooth_velocity: null
    Fc_negative: null
    Fs_negative: null
    offset: null
  controller:
    type: impedance
    stiffness: 7.5
    damping: null
    natural_frequency: 10.0
    damping_ratio: 1.0
    singular_damping: null
    null_space: null
  observers:
  - ndob
  compensation:
    source: observer
    observer: ndob
    model: null
  trajectory:
    type: exciting
    n_runs: 1
    q_center: null
    half_range: 0.4
    n_harmonics: 5
    base_frequency: 0.1
    v_max: 1.0
    a_max: 5.0
    margin: 0.1
    seed: 0
  disturbances: []
  residual_model: null
  sensors: null
params:
  duration: 2.0
  name: phantom_sample
  digits: 7
  topic: /joint_states
  seed: 1

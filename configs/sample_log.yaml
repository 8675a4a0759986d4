# The sample logs shipped with the package (sample_logs/ of the repository), what
# docs/learn_from_logs.md learns from:
#   phantom-ctrl sim --config sample_log --out sample_logs
# two 2 s free-motion runs of the framework's training setting (configs/framework.yaml's base:
# impedance control + NDOB compensation, 10 % model error, Stribeck friction, a seeded
# exciting trajectory), logged every control period (1 kHz), written as
#   phantom_sample.csv   run 1: t [s], q_i [rad], tau_cmd_i [N m], 7 significant digits
#   phantom_sample_bag/  run 2: a ROS 2 bag (MCAP, zstd) of sensor_msgs/msg/JointState
#                        (position, effort; velocity empty)
experiment: sample_log
base:
  robot: {name: phantom}
  sim: {dt: 0.001, substeps: 1, seed: 0}
  estimate: {model_error: 0.1, mass_matrix: 0.001}
  friction: {enabled: true}
  controller: {type: impedance, stiffness: 7.5}
  observers: [ndob]
  compensation: {source: observer, observer: ndob}
  trajectory:
    type: exciting
    n_harmonics: 5
    base_frequency: 0.1   # [Hz]
    v_max: 1.0            # [rad/s]
    a_max: 5.0            # [rad/s^2]
params:
  duration: 2.0           # [s] each log
  name: phantom_sample
  digits: 7               # significant digits in the CSV
  topic: /joint_states
  seed: 1                 # the exciting trajectories' seed

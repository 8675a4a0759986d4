# Learning the PHANToM's internal disturbance from recorded logs (docs/learn_from_logs.md):
#   python -m phantom_ctrl.learn --config configs/learn_phantom.yaml \
#       --log bag_dir --log run.csv --out out/learn_phantom
# robot, estimate and observers are the simulation config's sections (the same as in
# configs/framework.yaml); the observers are replayed offline on every log, the first one's
# estimate being the training target of the framework's fNN.
robot: {name: phantom}
estimate: {model_error: 0.1, mass_matrix: 0.001}   # e = 10 %, M_hat = 1e-3 I [kg m^2]
observers: [ndob]
model: {type: bayesian, hidden: 12, max_epochs: 300, random_state: 0}
topic: /joint_states   # sensor_msgs/msg/JointState in ROS 2 bags
dt: 0.001              # [s] control period the logs are resampled onto (1 kHz)
max_gap: 5             # [control periods] a longer stamp interval splits the log
skip_s: 0.2            # [s] observer start-up dropped from the training rows of each segment
min_segment_s: 0.5     # [s] shorter segments are reported and not used
train_every: 10        # training rows at 100 Hz, as the framework's

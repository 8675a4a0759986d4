"""Reading and writing files: every file the toolkit reads or writes is handled here.

- :mod:`~phantom_ctrl.io.log`: the simulator's log (:class:`RunLog`), its signal names and
  its Parquet form (:func:`read_log`);
- :mod:`~phantom_ctrl.io.output`: a command's output folder, written all at once or not at
  all (:func:`atomic_output`), and its JSON / YAML files;
- :mod:`~phantom_ctrl.io.robot_logs`: a robot's recorded logs — CSV, Parquet, ROS 2 bags —
  read into joint samples (:func:`read_joint_log`);
- :mod:`~phantom_ctrl.io.writers`: such logs written from arrays (:func:`write_csv`,
  :func:`write_bag`).
"""

"""phantom_ctrl.trajectories subpackage."""

"""phantom_ctrl.sim subpackage."""

"""phantom_ctrl.disturbances subpackage."""

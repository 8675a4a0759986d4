"""phantom_ctrl.observers subpackage."""

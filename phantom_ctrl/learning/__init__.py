"""phantom_ctrl.learning subpackage."""

"""phantom_ctrl.experiments subpackage."""

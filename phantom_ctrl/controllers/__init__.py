"""phantom_ctrl.controllers subpackage."""

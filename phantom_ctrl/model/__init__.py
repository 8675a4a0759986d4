"""phantom_ctrl.model subpackage."""

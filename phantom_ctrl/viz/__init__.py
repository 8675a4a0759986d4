"""phantom_ctrl.viz subpackage."""

"""Controllers: the impedance law (Eq. 3) and PD with gravity compensation (Eq. 4).

Each controller module declares its ``controller:`` config section and registers its factory
in :data:`phantom_ctrl.components.CONTROLLERS`; importing the package registers them.
"""

from phantom_ctrl.controllers import impedance, pd_gravity  # noqa: F401 - registers them

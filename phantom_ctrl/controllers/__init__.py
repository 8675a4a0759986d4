"""Controllers: the impedance law (Eq. 3), PD with gravity compensation (Eq. 4), and others.

Each controller module declares its ``controller:`` config section, registers its factory in
:data:`phantom_ctrl.components.CONTROLLERS` and its compiled law
(:mod:`phantom_ctrl.controllers.base`, the contract). Importing the package imports every
module in it, so a new controller is one new module: nothing else names it.
"""

import importlib
import pkgutil

for _module in pkgutil.iter_modules(__path__):
    importlib.import_module(f"{__name__}.{_module.name}")
del _module

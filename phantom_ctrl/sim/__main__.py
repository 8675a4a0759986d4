"""``python -m phantom_ctrl.sim``: see :mod:`phantom_ctrl.sim.cli`."""

import sys

from phantom_ctrl.sim.cli import main

sys.exit(main())

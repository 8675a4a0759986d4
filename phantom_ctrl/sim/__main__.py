"""``python -m phantom_ctrl.sim``: the entry point of :mod:`phantom_ctrl.commands.sim`."""

import sys

from phantom_ctrl.commands.sim import main

sys.exit(main())

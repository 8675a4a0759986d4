"""``python -m phantom_ctrl.sweep``: the entry point of :mod:`phantom_ctrl.commands.sweep`."""

import sys

from phantom_ctrl.commands.sweep import main

sys.exit(main())

"""``python -m phantom_ctrl.viz``: the entry point of :mod:`phantom_ctrl.commands.viz`."""

import sys

from phantom_ctrl.commands.viz import main

sys.exit(main())

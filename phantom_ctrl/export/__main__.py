"""``python -m phantom_ctrl.export``: the entry point of :mod:`phantom_ctrl.commands.export`."""

import sys

from phantom_ctrl.commands.export import main

sys.exit(main())

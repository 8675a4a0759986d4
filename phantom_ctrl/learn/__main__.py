"""``python -m phantom_ctrl.learn``: the entry point of :mod:`phantom_ctrl.commands.learn`."""

import sys

from phantom_ctrl.commands.learn import main

sys.exit(main())

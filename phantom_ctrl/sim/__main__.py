"""``python -m phantom_ctrl.sim``: the entry point of :mod:`phantom_ctrl.cli`."""

import sys

from phantom_ctrl.cli import main

sys.exit(main())

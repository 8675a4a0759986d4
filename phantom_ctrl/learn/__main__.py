"""``python -m phantom_ctrl.learn``: the entry point of :mod:`phantom_ctrl.learn.cli`."""

import sys

from phantom_ctrl.learn.cli import main

sys.exit(main())

"""``python -m phantom_ctrl.viz``: see :mod:`phantom_ctrl.viz.cli`."""

import sys

from phantom_ctrl.viz.cli import main

sys.exit(main())

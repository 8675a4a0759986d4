"""``python -m phantom_ctrl.sweep``: see :mod:`phantom_ctrl.sweep.core`."""

import sys

from phantom_ctrl.sweep.core import main

sys.exit(main())

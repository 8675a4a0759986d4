"""``python -m phantom_ctrl.export``: the entry point of :mod:`phantom_ctrl.export.cli`."""

import sys

from phantom_ctrl.export.cli import main

sys.exit(main())

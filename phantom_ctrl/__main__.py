"""``python -m phantom_ctrl``: the ``phantom-ctrl`` command (:mod:`phantom_ctrl.command`)."""

import sys

from phantom_ctrl.command import main

sys.exit(main())
